//! Bad input gets a typed error with file and line, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::mocap::{MocapError, MocapErrorKind, Motion, Skeleton};

fn skel07() -> Skeleton {
    Skeleton::from_asf_file(common::data().join("cmu/07.asf")).unwrap()
}

fn amc07() -> String {
    std::fs::read_to_string(common::data().join("cmu/07_01.amc")).unwrap()
}

fn asf07() -> String {
    std::fs::read_to_string(common::data().join("cmu/07.asf")).unwrap()
}

/// 1-based number of the first line equal to `needle` (trimmed).
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.trim() == needle).unwrap() + 1
}

fn amc_err(text: &str) -> MocapError {
    Motion::from_amc_str(text, &skel07()).unwrap_err()
}

fn asf_err(text: &str) -> MocapError {
    Skeleton::from_asf_str(text).unwrap_err()
}

#[test]
fn empty_files() {
    assert!(matches!(amc_err("").kind, MocapErrorKind::Empty));
    assert!(matches!(
        amc_err("\n  \r\n# only a comment\n").kind,
        MocapErrorKind::Empty
    ));
    assert!(matches!(asf_err("").kind, MocapErrorKind::Empty));
    // Headers but no frame.
    assert!(matches!(
        amc_err(":FULLY-SPECIFIED\n:DEGREES\n").kind,
        MocapErrorKind::NoFrames
    ));
}

#[test]
fn binary_garbage() {
    let garbage: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 24) as u8)
        .collect();
    let e = Motion::from_amc_bytes(&garbage, &skel07()).unwrap_err();
    assert!(matches!(e.kind, MocapErrorKind::Binary), "{e}");
    let e = Skeleton::from_asf_bytes(&garbage).unwrap_err();
    assert!(matches!(e.kind, MocapErrorKind::Binary), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("garbage.amc");
    std::fs::write(&p, &garbage).unwrap();
    let e = Motion::from_amc_file(&p, &skel07()).unwrap_err();
    assert!(e.to_string().contains("garbage.amc"), "{e}");
}

#[test]
fn truncated_frame_names_the_missing_bone() {
    let text = amc07();
    // Cut frame 3 after its `lowerback` line.
    let cut = line_of(&text, "3") + 2;
    let truncated: String = text.lines().take(cut).collect::<Vec<_>>().join("\n");
    let e = amc_err(&truncated);
    match &e.kind {
        MocapErrorKind::MissingBone { frame, bone } => {
            assert_eq!(*frame, 3);
            assert_eq!(bone, "lfemur"); // the first bone, in ASF order, that the frame lacks
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(e.line, Some(cut));
    // A frame missing a bone in the middle of the file: the error sits at the next frame number.
    let text = amc07();
    let drop = line_of(&text, "5") + 3;
    let holed: String = text
        .lines()
        .enumerate()
        .filter(|(i, _)| i + 1 != drop)
        .map(|(_, l)| l)
        .collect::<Vec<_>>()
        .join("\n");
    let e = amc_err(&holed);
    assert!(
        matches!(e.kind, MocapErrorKind::MissingBone { frame: 5, .. }),
        "{e}"
    );
    assert_eq!(e.line, Some(line_of(&holed, "6")));
}

#[test]
fn unknown_bone() {
    let text = amc07().replacen("lowerback", "lowerbak", 1);
    let e = amc_err(&text);
    assert!(
        matches!(&e.kind, MocapErrorKind::UnknownBone(b) if b == "lowerbak"),
        "{e}"
    );
    assert_eq!(e.line, Some(6));
    assert!(e.to_string().starts_with("line 6: unknown bone"), "{e}");
}

#[test]
fn wrong_value_count() {
    let text = amc07().replacen("rradius 18.5852", "rradius 18.5852 1.0", 1);
    let e = amc_err(&text);
    assert!(
        matches!(
            &e.kind,
            MocapErrorKind::WrongValueCount {
                expected: 1,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.line, Some(line_of(&text, "rradius 18.5852 1.0")));
}

#[test]
fn non_numbers_nan_and_infinity() {
    for (bad, nan) in [
        ("abc", false),
        ("NaN", true),
        ("inf", true),
        ("-inf", true),
        ("1e999", true),
    ] {
        let text = amc07().replacen("rradius 18.5852", &format!("rradius {bad}"), 1);
        let e = amc_err(&text);
        if nan {
            assert!(matches!(e.kind, MocapErrorKind::NonFinite(_)), "{bad}: {e}");
        } else {
            assert!(
                matches!(e.kind, MocapErrorKind::NotANumber(_)),
                "{bad}: {e}"
            );
        }
        assert_eq!(e.line, Some(line_of(&text, &format!("rradius {bad}"))));
    }
    let text = asf07().replacen("length 6.92462", "length six", 1);
    let e = asf_err(&text);
    assert!(matches!(e.kind, MocapErrorKind::NotANumber(_)), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "length six")));
}

#[test]
fn gaps_and_repeats_in_frame_numbers() {
    let text = amc07();
    let l4 = line_of(&text, "4");
    let gap: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == l4 { "5" } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    let e = amc_err(&gap);
    assert!(
        matches!(&e.kind, MocapErrorKind::FrameSequence { expected: 4, .. }),
        "{e}"
    );
    assert_eq!(e.line, Some(l4));
    let repeat: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == l4 { "3" } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    let e = amc_err(&repeat);
    assert!(
        matches!(&e.kind, MocapErrorKind::FrameSequence { expected: 4, .. }),
        "{e}"
    );
    // A file that does not start at frame 1.
    let e = amc_err(":FULLY-SPECIFIED\n:DEGREES\n2\n");
    assert!(
        matches!(&e.kind, MocapErrorKind::FrameSequence { expected: 1, .. }),
        "{e}"
    );
}

#[test]
fn hierarchy_naming_an_undefined_bone() {
    let text = asf07().replacen("lfemur ltibia", "lfemur ltibbia", 1);
    let e = asf_err(&text);
    assert!(
        matches!(&e.kind, MocapErrorKind::UndefinedInHierarchy(b) if b == "ltibbia"),
        "{e}"
    );
    assert_eq!(e.line, Some(line_of(&text, "lfemur ltibbia")));
}

#[test]
fn cycles_in_the_hierarchy() {
    // ltibia → lfemur closes a loop lfemur → ltibia → lfemur (lfemur gets two parents).
    let text = asf07().replacen("ltibia lfoot", "ltibia lfoot lfemur", 1);
    let e = asf_err(&text);
    assert!(matches!(e.kind, MocapErrorKind::HierarchyCycle(_)), "{e}");
    // A detached loop: lhipjoint no longer hangs from root; lfoot → lhipjoint closes the loop.
    let text = asf07()
        .replacen(
            "root lhipjoint rhipjoint lowerback",
            "root rhipjoint lowerback",
            1,
        )
        .replacen("lfoot ltoes", "lfoot ltoes lhipjoint", 1);
    let e = asf_err(&text);
    assert!(matches!(e.kind, MocapErrorKind::HierarchyCycle(_)), "{e}");
    // A bone that is its own parent.
    let text = asf07().replacen("lfoot ltoes", "lfoot ltoes lfoot", 1);
    assert!(matches!(
        asf_err(&text).kind,
        MocapErrorKind::HierarchyCycle(_)
    ));
}

#[test]
fn a_bone_left_out_of_the_hierarchy_names_its_block() {
    // lhipjoint no longer hangs from root, and nothing else holds it.
    let text = asf07().replacen(
        "root lhipjoint rhipjoint lowerback",
        "root rhipjoint lowerback",
        1,
    );
    let e = asf_err(&text);
    assert!(
        matches!(&e.kind, MocapErrorKind::Disconnected(b) if b == "lhipjoint"),
        "{e}"
    );
    // The line of the bone's `begin`: the one before `id 1` (lhipjoint is bone 1).
    assert_eq!(e.line, Some(line_of(&text, "id 1") - 1), "{e}");
    assert_eq!(
        text.lines().nth(e.line.unwrap() - 1).map(str::trim),
        Some("begin")
    );
}

#[test]
fn amc_of_another_skeleton() {
    // A skeleton with other bones (a two-bone arm) cannot read a CMU motion.
    let arm = ":version 1.10\n:name ARM\n:units\n  mass 1.0\n  length 1.0\n  angle deg\n\
               :root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n\
               :bonedata\n  begin\n    id 1\n    name upper\n    direction 1 0 0\n    length 3\n\
               axis 0 0 0 XYZ\n    dof rx ry rz\n  end\n  begin\n    id 2\n    name fore\n\
               direction 1 0 0\n    length 2\n    axis 0 0 0 XYZ\n    dof rx\n  end\n\
               :hierarchy\n  begin\n    root upper\n    upper fore\n  end\n";
    let skel = Skeleton::from_asf_str(arm).unwrap();
    assert_eq!(skel.joint_dof_count(), 4);
    let e = Motion::from_amc_str(&amc07(), &skel).unwrap_err();
    assert!(matches!(e.kind, MocapErrorKind::UnknownBone(_)), "{e}");
    assert_eq!(e.line, Some(6));
    // And its own motion cannot be written against a CMU skeleton.
    let own = Motion::from_amc_str("1\nroot 0 0 0 0 0 0\nupper 1 2 3\nfore 4\n", &skel).unwrap();
    assert!(matches!(
        own.to_amc_string(&skel07()).unwrap_err().kind,
        MocapErrorKind::SkeletonMismatch(_)
    ));
}

#[test]
fn structural_asf_errors_have_lines() {
    let text = asf07().replacen("dof rx ry rz", "dof rx ry qq", 1);
    let e = asf_err(&text);
    assert!(matches!(e.kind, MocapErrorKind::Syntax(_)), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "dof rx ry qq")));
    let text = asf07().replacen("name ltibia", "name lfemur", 1);
    assert!(matches!(
        asf_err(&text).kind,
        MocapErrorKind::DuplicateBone(_)
    ));
    // Missing `end`.
    let text = asf07().replacen("  end\n  begin\n     id 2", "  begin\n     id 2", 1);
    assert!(matches!(asf_err(&text).kind, MocapErrorKind::Syntax(_)));
    // An AMC file given as ASF (and vice versa).
    assert!(Skeleton::from_asf_str(&amc07()).is_err());
    assert!(Motion::from_amc_str(&asf07(), &skel07()).is_err());
}

#[test]
fn crlf_and_lf_give_the_same_result() {
    let lf = asf07();
    let crlf = lf.replace('\n', "\r\n");
    assert_eq!(
        Skeleton::from_asf_str(&lf).unwrap(),
        Skeleton::from_asf_str(&crlf).unwrap()
    );
    let amc = amc07();
    let skel = skel07();
    assert_eq!(
        Motion::from_amc_str(&amc, &skel).unwrap(),
        Motion::from_amc_str(&amc.replace('\n', "\r\n"), &skel).unwrap()
    );
}

#[test]
fn errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("broken.amc");
    std::fs::write(&p, amc07().replacen("lowerback", "nosuchbone", 1)).unwrap();
    let e = Motion::from_amc_file(&p, &skel07()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("broken.amc:6: unknown bone `nosuchbone`"),
        "{msg}"
    );
    let e = Skeleton::from_asf_file(dir.path().join("missing.asf")).unwrap_err();
    assert!(matches!(e.kind, MocapErrorKind::Io(_)));
    assert!(e.to_string().contains("missing.asf"));
}

/// Edits of a real file, as (operation, line, token, argument) indices: delete a line,
/// duplicate it elsewhere, swap two lines, cut a line short, or replace or insert a token
/// from a list of troublemakers.
fn mutate(text: &str, edits: &[(u8, usize, usize, usize)]) -> String {
    const TOKENS: &[&str] = &[
        "",
        "-",
        "1e400",
        "nan",
        "inf",
        "-inf",
        "0",
        "-1",
        "2147483648",
        "18446744073709551616",
        "1,5",
        "root",
        "begin",
        "end",
        ":bonedata",
        ":hierarchy",
        ":root",
        "dof",
        "limits",
        "(",
        ")",
        "axis",
        "XYZ",
        "rx",
        "tx",
        "name",
        "length",
        "lfemur",
        ":DEGREES",
        "angle",
        "rad",
        "order",
        "1e-320",
        "#",
    ];
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for &(op, a, b, c) in edits {
        if lines.is_empty() {
            break;
        }
        let i = a % lines.len();
        match op % 6 {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(b % lines.len(), l);
            }
            2 => {
                let j = b % lines.len();
                lines.swap(i, j);
            }
            3 => {
                let cut = lines[i].char_indices().nth(c % 16).map_or(0, |(p, _)| p);
                lines[i].truncate(cut);
            }
            _ => {
                let mut toks: Vec<&str> = lines[i].split_whitespace().collect();
                let t = TOKENS[c % TOKENS.len()];
                if toks.is_empty() || op % 6 == 5 {
                    toks.insert(b % (toks.len() + 1), t);
                } else {
                    let k = b % toks.len();
                    toks[k] = t;
                }
                lines[i] = toks.join(" ");
            }
        }
    }
    lines.join("\n")
}

/// Errors about one line must name a line of the text.
fn check_line(e: &MocapError, text: &str) {
    let lines = text.lines().count();
    match e.kind {
        MocapErrorKind::Empty | MocapErrorKind::NoFrames | MocapErrorKind::Binary => {}
        MocapErrorKind::Syntax(ref m) if m.contains("no `:root` section") => {}
        _ => {
            let l = e.line.unwrap_or_else(|| panic!("no line in `{e}`"));
            assert!((1..=lines).contains(&l), "line {l} of {lines}: {e}");
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

    /// Edited real files never panic the readers, the forward kinematics or the writers, and
    /// every error about a line names one.
    #[test]
    fn edited_real_files_give_errors_not_panics(
        asf_edits in proptest::collection::vec((0u8..6, 0usize..10_000, 0usize..64, 0usize..64), 1..4),
        amc_edits in proptest::collection::vec((0u8..6, 0usize..10_000, 0usize..64, 0usize..64), 1..4),
    ) {
        let amc: String = amc07().lines().take(3 + 30 * 30).map(|l| format!("{l}\n")).collect();
        let skel = skel07();
        let asf = mutate(&asf07(), &asf_edits);
        match Skeleton::from_asf_str(&asf) {
            Ok(s) => {
                let _ = s.to_asf_string();
                if let Ok(m) = Motion::from_amc_str(&amc, &s) {
                    let k = haga::kinematics::Kinematics::new(&s);
                    let mut out = haga::kinematics::JointPositions::default();
                    m.frames.iter().for_each(|p| k.forward(p, &mut out));
                    let _ = haga::mocap::bvh::to_bvh_string(&s, &m, haga::mocap::bvh::BvhOptions::centimetres(&s));
                }
            }
            Err(e) => check_line(&e, &asf),
        }
        let edited = mutate(&amc, &amc_edits);
        match Motion::from_amc_str(&edited, &skel) {
            Ok(m) => {
                let text = m.to_amc_string(&skel).unwrap();
                let back = Motion::from_amc_str(&text, &skel).unwrap();
                proptest::prop_assert_eq!(back.frames.len(), m.frames.len());
            }
            Err(e) => check_line(&e, &edited),
        }
    }
}
