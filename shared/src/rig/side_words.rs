//! The side and row words in joint names (`mixamorig:LeftUpLeg`,
//! `DEF-thigh.L`, `UpperLegR`, `thigh_l`, `Bip01 L Thigh`, `FrontLeg_L`):
//! a rig's own statement of which leg is which, read before geometry
//! because exporters disagree about which way a character faces.
//! Names never decide what is a leg; only how one is named.

/// A side word: the character's own left or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SideWord {
    Left,
    Right,
}

/// A row word, front to back.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RowWord {
    Front,
    Mid,
    Hind,
}

/// The words of a joint name, lower-case: split at every non-alphanumeric
/// character, at lower→upper case changes (`UpperLegR` → upper, leg, r),
/// before the last capital of a capital run that starts a word (`LHip` →
/// l, hip) and between letters and digits.
pub fn words(name: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in name.split(|c: char| !c.is_alphanumeric()) {
        let chars: Vec<char> = part.chars().collect();
        let mut word = String::new();
        for (i, &c) in chars.iter().enumerate() {
            let prev = i.checked_sub(1).map(|k| chars[k]);
            let next = chars.get(i + 1).copied();
            let split = prev.is_some_and(|p| {
                (p.is_lowercase() && c.is_uppercase())
                    || (p.is_uppercase()
                        && c.is_uppercase()
                        && next.is_some_and(|n| n.is_lowercase()))
                    || (p.is_alphabetic() != c.is_alphabetic())
            });
            if split && !word.is_empty() {
                out.push(std::mem::take(&mut word));
            }
            word.extend(c.to_lowercase());
        }
        if !word.is_empty() {
            out.push(word);
        }
    }
    out
}

/// The side a name states: its side words all agree (`None` without any,
/// or with both). CJK rigs write 左 / 右.
pub fn side(name: &str) -> Option<SideWord> {
    let mut found = None;
    let mut note = |s: SideWord| match found {
        None => found = Some(Some(s)),
        Some(Some(f)) if f != s => found = Some(None),
        _ => {}
    };
    for w in words(name) {
        match w.as_str() {
            "left" | "l" | "lft" | "lt" => note(SideWord::Left),
            "right" | "r" | "rt" | "rgt" => note(SideWord::Right),
            _ => {}
        }
    }
    if name.contains('左') {
        note(SideWord::Left);
    }
    if name.contains('右') {
        note(SideWord::Right);
    }
    found.flatten()
}

/// The row a name states (`FrontLeg`, `hind_leg`, `BackLeg.L`,
/// `rear_thigh`, `MidLeg`), `None` without one or with two. Read from a
/// leg's hip only: lower down, "back" is the heel (`FootBack`) and "mid"
/// a middle segment (`MidLeg`).
pub fn row(name: &str) -> Option<RowWord> {
    let mut found: Option<Option<RowWord>> = None;
    for w in words(name) {
        let r = match w.as_str() {
            "front" => RowWord::Front,
            "mid" | "middle" => RowWord::Mid,
            "hind" | "back" | "rear" => RowWord::Hind,
            _ => continue,
        };
        found = match found {
            None => Some(Some(r)),
            Some(Some(f)) if f == r => Some(Some(f)),
            _ => Some(None),
        };
    }
    found.flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_split_into_words() {
        assert_eq!(
            words("mixamorig:LeftUpLeg"),
            ["mixamorig", "left", "up", "leg"]
        );
        assert_eq!(words("DEF-thigh.L"), ["def", "thigh", "l"]);
        assert_eq!(words("UpperLegR"), ["upper", "leg", "r"]);
        assert_eq!(words("LHipJoint"), ["l", "hip", "joint"]);
        assert_eq!(words("b_LeftLeg01_015"), ["b", "left", "leg", "01", "015"]);
        assert_eq!(words("Bip01 L Thigh"), ["bip", "01", "l", "thigh"]);
    }

    #[test]
    fn sides_come_from_side_words_only() {
        use SideWord::*;
        for (name, want) in [
            ("mixamorig:LeftUpLeg", Some(Left)),
            ("mixamorig:RightUpLeg", Some(Right)),
            ("DEF-thigh.L", Some(Left)),
            ("UpperLegR", Some(Right)),
            ("FootL", Some(Left)),
            ("thigh_l", Some(Left)),
            ("Bip01 R Calf", Some(Right)),
            ("Lt_Thigh", Some(Left)),
            ("Rt_Thigh", Some(Right)),
            ("Belt", None),
            ("lThigh", Some(Left)),
            ("左足", Some(Left)),
            ("LeftRightLeg", None),
            ("Leg", None),
            ("Lower", None),
            ("Hips", None),
            ("Root", None),
        ] {
            assert_eq!(side(name), want, "{name}");
        }
    }

    #[test]
    fn rows_come_from_row_words_only() {
        use RowWord::*;
        for (name, want) in [
            ("FrontLeg_L", Some(Front)),
            ("hind_thigh.R", Some(Hind)),
            ("BackLeg.L", Some(Hind)),
            ("MidLegL", Some(Mid)),
            ("b_LeftForeArm", None),
            ("FrontBackLeg", None),
            ("UpperLeg.L", None),
        ] {
            assert_eq!(row(name), want, "{name}");
        }
    }
}
