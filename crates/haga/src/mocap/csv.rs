//! Joint angles as CSV: one row per frame, one column per DOF, for spreadsheets, pandas and
//! biomechanics tools that do not read AMC.
//!
//! Hand-written (a few lines; the values need no quoting): the header is `frame,time_s`
//! followed by the names of [`Skeleton::dof_table`] (`root.tx`, …, `root.rz`, `lowerback.rx`,
//! …, `lfemur.rx`, …), in the AMC file's order. Values are in the AMC's units and
//! conventions: the root translation in ASF units (`Skeleton::units`), every angle in degrees,
//! each bone's rotation about the axes of its ASF `axis` frame, the root's composed in its
//! `order`. `frame` counts from 1 as in AMC files; `time_s` is `(frame − 1) / frame_rate`
//! (the motion's rate, or the CMU capture rate where that is not a positive number).
//! Numbers print in their shortest exact form, so the file reads back to the same values.

use super::{Channel, MocapError, Motion, Skeleton};
use std::fmt::Write as _;

/// The motion as CSV text (see the module documentation).
///
/// ```
/// # let data = haga::data::locate_data(None).unwrap();
/// use haga::mocap::{Motion, Skeleton, csv::to_csv_string};
/// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
/// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
/// let text = to_csv_string(&skel, &walk)?;
/// let header = text.lines().next().unwrap();
/// assert!(header.starts_with("frame,time_s,root.tx,root.ty,root.tz,root.rx,"));
/// assert_eq!(header.split(',').count(), 2 + 62);
/// assert_eq!(text.lines().count(), 1 + walk.len());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn to_csv_string(skeleton: &Skeleton, motion: &Motion) -> Result<String, MocapError> {
    motion.check_against(skeleton)?;
    let table = skeleton.dof_table();
    let roots: Vec<Channel> = table
        .iter()
        .filter(|d| d.bone.is_none())
        .map(|d| d.channel)
        .collect();
    let mut s = String::with_capacity((motion.len() + 1) * 16 * (table.len() + 2));
    s.push_str("frame,time_s");
    for d in &table {
        s.push(',');
        s.push_str(&d.name);
    }
    s.push('\n');
    let rate = if motion.frame_rate > 0.0 {
        motion.frame_rate
    } else {
        super::CMU_FRAME_RATE
    };
    for (i, p) in motion.frames.iter().enumerate() {
        let _ = write!(s, "{},{}", i + 1, i as f64 / rate);
        for &c in &roots {
            let _ = write!(s, ",{}", p.root_value(c));
        }
        for v in &p.joints {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_reads_back_exactly_under_its_dof_name() {
        let d = crate::data::locate_data(None).unwrap();
        let skel = Skeleton::from_asf_file(d.join("cmu/35.asf")).unwrap();
        let mut run = Motion::from_amc_file(d.join("cmu/35_17.amc"), &skel).unwrap();
        run.frames.truncate(20);
        run.frame_rate = 30.0;
        let text = to_csv_string(&skel, &run).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let table = skel.dof_table();
        assert_eq!(header.len(), 2 + table.len());
        for (k, line) in lines.enumerate() {
            let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells.len(), header.len());
            assert_eq!(cells[0], (k + 1) as f64);
            assert_eq!(cells[1], k as f64 / 30.0);
            let p = &run.frames[k];
            for (entry, &v) in table.iter().zip(&cells[2..]) {
                let want = match entry.bone {
                    None => p.root_value(entry.channel),
                    Some(b) => {
                        let bone = &skel.bones[b];
                        let at = bone.dofs.iter().position(|&c| c == entry.channel).unwrap();
                        p.joints[skel.joint_offsets()[b] + at]
                    }
                };
                assert_eq!(
                    v.to_bits(),
                    want.to_bits(),
                    "frame {} {}",
                    k + 1,
                    entry.name
                );
            }
        }
        // The knee's flexion column holds the knee's values.
        let col = header.iter().position(|&h| h == "ltibia.rx").unwrap();
        let knee = skel
            .joint_dofs()
            .iter()
            .position(|e| e.name == "ltibia.rx")
            .unwrap();
        let first: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(
            first[col].parse::<f64>().unwrap(),
            run.frames[0].joints[knee]
        );
    }

    #[test]
    fn a_motion_of_another_skeleton_is_an_error() {
        let d = crate::data::locate_data(None).unwrap();
        let skel = Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
        let mut walk = Motion::from_amc_file(d.join("cmu/07_01.amc"), &skel).unwrap();
        walk.frames[3].joints.pop();
        assert!(to_csv_string(&skel, &walk).is_err());
    }
}
