//! Rig files: the legs written down by hand (or by `footfall analyze
//! --write-rig`), overriding detection.
//!
//! ```json
//! {
//!   "ground_height": 0.0,
//!   "legs": [
//!     { "name": "left", "hip": "thigh_l", "ankle": "foot_l", "toe": "toe_l",
//!       "heel_offset": [0.0, -0.08, -0.06], "toe_tip_offset": [0.0, -0.025, 0.07],
//!       "foot_length": 0.26, "foot_width": 0.09 },
//!     { "name": "right", "hip": "thigh_r", "ankle": "foot_r" }
//!   ],
//!   "groups": [
//!     { "name": "walking", "clips": ["walk", "idle"] },
//!     { "name": "sneaking", "clips": ["sneak", "crouch"] }
//!   ]
//! }
//! ```
//!
//! `groups` (optional) puts the clips in motion groups (SPEC 1), whose
//! weights a game sets per character (`Character::set_group_weights`).
//!
//! Only `name`, `hip` and `ankle` are required. Whatever is left out is
//! derived exactly as [`detect`](super::detect) derives it, from the same
//! samples: the toe, the markers and foot size ([`markers`](super::markers)),
//! the ground height. Unknown fields are an error, so a typo cannot be
//! silently ignored.

use super::detect::{DetectOptions, Survey, MAX_LEGS};
use super::{Leg, Rig};
use crate::{skeleton::JointIndex, Error, Model, Skeleton};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A rig file (see the module docs for the format).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    /// Height of the floor the clips were animated on (SPEC §0), in model
    /// units; measured like detection does when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground_height: Option<f32>,
    /// One to [`MAX_LEGS`] legs.
    pub legs: Vec<LegSpec>,
    /// Motion groups (SPEC 1): `[{"name": "walking", "clips": ["Walk",
    /// "Idle"]}, …]`, checked against the clips when the character is set
    /// up. Absent: one group of every cycle and the first grounded clip.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<crate::blend::GroupSpec>,
}

/// One leg of a [`RigFile`]; joints are named as in the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    /// The leg's name (unique in the file), e.g. `left`, `front_right`.
    pub name: String,
    /// Where the leg leaves the body; the IK chain starts here.
    pub hip: String,
    /// The joint that rotates the foot.
    pub ankle: String,
    /// The joint that bends the toes; default: the ankle's child that
    /// bends and reaches lowest (as detection picks it), else the ankle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toe: Option<String>,
    /// Last joint of the leg's own limb in the IK chain, for rigs whose
    /// foot is a separate effector (not below the shin); default: the
    /// ankle. The chain `hip..=chain_tip` needs at least two segments, or
    /// one when `chain_tip` is a shin whose end carries the foot (the
    /// chain then ends with the ankle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain_tip: Option<String>,
    /// Heel marker in the ankle's joint space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heel_offset: Option<[f32; 3]>,
    /// Toe-tip marker in the toe's joint space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toe_tip_offset: Option<[f32; 3]>,
    /// Heel to toe tip on the ground, model units; positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_length: Option<f32>,
    /// Across the sole, model units; positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_width: Option<f32>,
}

impl LegSpec {
    fn needs_markers(&self) -> bool {
        self.heel_offset.is_none()
            || self.toe_tip_offset.is_none()
            || self.foot_length.is_none()
            || self.foot_width.is_none()
    }
}

/// A leg's joints, resolved and checked.
struct Joints {
    chain: Vec<JointIndex>,
    chain_tip: JointIndex,
    ankle: JointIndex,
    toe: Option<JointIndex>,
}

impl RigFile {
    /// Parses and validates (see [`RigFile::validate`]). Syntax errors
    /// keep serde's line and column.
    pub fn from_json(text: &str) -> Result<RigFile, Error> {
        let file: RigFile = serde_json::from_str(text)
            .map_err(|e| Error::invalid(format!("rig file is not valid: {e}")))?;
        file.validate()?;
        Ok(file)
    }

    /// Pretty JSON, fields that are `None` left out.
    pub fn to_json_pretty(&self) -> String {
        // Plain structs with string keys and numbers: serialisation cannot
        // fail. (Rigs from detection and `resolve` hold finite numbers
        // only; serde_json would write a non-finite one as `null`.)
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// A file that reproduces `rig` exactly on the same model: every field
    /// filled in. Joints are named from `skeleton`; an index outside it is
    /// written as `#index`, which [`RigFile::resolve`] rejects.
    pub fn from_rig(rig: &Rig, skeleton: &Skeleton) -> RigFile {
        let name = |j: JointIndex| {
            skeleton
                .joints()
                .get(j as usize)
                .map_or_else(|| format!("#{j}"), |joint| joint.name.clone())
        };
        RigFile {
            groups: rig.groups.clone(),
            ground_height: Some(rig.ground_height),
            legs: rig
                .legs
                .iter()
                .map(|l| LegSpec {
                    name: l.name.clone(),
                    hip: name(l.hip),
                    ankle: name(l.ankle),
                    toe: Some(name(l.toe)),
                    chain_tip: Some(name(l.chain_tip)),
                    heel_offset: Some(l.heel_offset.to_array()),
                    toe_tip_offset: Some(l.toe_tip_offset.to_array()),
                    foot_length: Some(l.foot_length),
                    foot_width: Some(l.foot_width),
                })
                .collect(),
        }
    }

    /// Checks what needs no model: 1..=[`MAX_LEGS`] legs with unique,
    /// non-empty names; finite numbers; positive foot sizes.
    pub fn validate(&self) -> Result<(), Error> {
        if self.legs.is_empty() {
            return Err(Error::invalid("rig file has no legs"));
        }
        if self.legs.len() > MAX_LEGS {
            return Err(Error::invalid(format!(
                "rig file has {} legs, more than the limit of {MAX_LEGS}",
                self.legs.len()
            )));
        }
        if let Some(g) = self.ground_height {
            if !g.is_finite() {
                return Err(Error::invalid(format!(
                    "rig file ground_height is {g}; it must be finite"
                )));
            }
        }
        for (i, leg) in self.legs.iter().enumerate() {
            validate_leg(leg)?;
            if self.legs[..i].iter().any(|other| other.name == leg.name) {
                return Err(Error::invalid(format!(
                    "rig file has two legs named '{}'",
                    leg.name
                )));
            }
        }
        Ok(())
    }

    /// The rig on `model`, with the default detection options for
    /// whatever is derived.
    pub fn resolve(&self, model: &Model) -> Result<Rig, Error> {
        self.resolve_with(model, &DetectOptions::default())
    }

    /// The rig on `model`: names become joints, missing values are derived
    /// as [`detect_with`](super::detect::detect_with) derives them with
    /// `options`.
    ///
    /// Fails with [`Error::Invalid`] naming the leg and the problem: an
    /// unknown joint (with similar names suggested), a chain tip not below
    /// the hip or fewer than two segments, a toe not at or below the
    /// ankle, an ankle inside its own separate-foot chain, two legs
    /// sharing joints, or a failed measurement.
    pub fn resolve_with(&self, model: &Model, options: &DetectOptions) -> Result<Rig, Error> {
        self.validate()?;
        options.validate()?;
        let sk = &model.skeleton;
        let joints = self
            .legs
            .iter()
            .map(|l| resolve_joints(l, sk))
            .collect::<Result<Vec<_>, _>>()?;
        check_disjoint(&self.legs, &joints, sk)?;
        let needs_survey = self.ground_height.is_none()
            || self
                .legs
                .iter()
                .zip(&joints)
                .any(|(l, j)| j.toe.is_none() || l.needs_markers());
        let survey = if needs_survey {
            Some(Survey::new(model, options)?)
        } else {
            None
        };
        let survey = || {
            survey
                .as_ref()
                .ok_or_else(|| Error::invalid("rig file: nothing to derive from"))
        };
        let mut legs = Vec::with_capacity(self.legs.len());
        for (spec, j) in self.legs.iter().zip(joints) {
            let toe = match j.toe {
                Some(t) => t,
                None => survey()?.toe_for(j.ankle),
            };
            let derived = if spec.needs_markers() {
                Some(survey()?.foot_markers(j.ankle, toe, &j.chain)?)
            } else {
                None
            };
            let pick = |given: Option<[f32; 3]>, d: Option<Vec3>| {
                given.map(Vec3::from).or(d).unwrap_or(Vec3::ZERO)
            };
            legs.push(Leg {
                name: spec.name.clone(),
                hip: j.chain[0],
                heel_offset: pick(spec.heel_offset, derived.map(|m| m.heel_offset)),
                toe_tip_offset: pick(spec.toe_tip_offset, derived.map(|m| m.toe_tip_offset)),
                foot_length: spec
                    .foot_length
                    .or(derived.map(|m| m.foot_length))
                    .unwrap_or(0.0),
                foot_width: spec
                    .foot_width
                    .or(derived.map(|m| m.foot_width))
                    .unwrap_or(0.0),
                chain: j.chain,
                chain_tip: j.chain_tip,
                ankle: j.ankle,
                toe,
            });
        }
        let ground_height = match self.ground_height {
            Some(g) => g,
            None => survey()?.ground_height(&legs),
        };
        Ok(Rig {
            legs,
            ground_height,
            groups: self.groups.clone(),
        })
    }
}

/// Finite numbers, positive sizes, a name.
fn validate_leg(leg: &LegSpec) -> Result<(), Error> {
    let name = &leg.name;
    if name.trim().is_empty() {
        return Err(Error::invalid("rig file has a leg with an empty name"));
    }
    for (field, v) in [
        ("heel_offset", leg.heel_offset),
        ("toe_tip_offset", leg.toe_tip_offset),
    ] {
        if let Some(v) = v {
            if v.iter().any(|c| !c.is_finite()) {
                return Err(Error::invalid(format!(
                    "rig file leg '{name}': {field} {v:?} is not finite"
                )));
            }
        }
    }
    for (field, v) in [
        ("foot_length", leg.foot_length),
        ("foot_width", leg.foot_width),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(format!(
                    "rig file leg '{name}': {field} is {v}; it must be a positive number"
                )));
            }
        }
    }
    Ok(())
}

/// Names to joints, with the structural checks of one leg.
fn resolve_joints(leg: &LegSpec, sk: &Skeleton) -> Result<Joints, Error> {
    let name = &leg.name;
    let hip = find(sk, name, "hip", &leg.hip)?;
    let ankle = find(sk, name, "ankle", &leg.ankle)?;
    let chain_tip = match &leg.chain_tip {
        Some(t) => find(sk, name, "chain_tip", t)?,
        None => ankle,
    };
    let tip_name = &sk.joint(chain_tip).name;
    let Some(mut chain) = sk.chain(hip, chain_tip) else {
        return Err(Error::invalid(format!(
            "rig file leg '{name}': '{tip_name}' is not below the hip '{}', so they do not form a chain",
            leg.hip
        )));
    };
    if chain_tip != ankle && (chain.contains(&ankle) || sk.chain(ankle, hip).is_some()) {
        return Err(Error::invalid(format!(
            "rig file leg '{name}': the ankle '{}' is on or above the chain to '{tip_name}'; \
             give chain_tip only when the foot is a separate effector outside the leg chain",
            leg.ankle
        )));
    }
    // A chain_tip one segment below the hip is a shin with no joint at its
    // end: the separate foot it carries ends the chain (see `Leg::chain`).
    if chain_tip != ankle && chain.len() == 2 {
        chain.push(ankle);
    }
    if chain.len() < 3 {
        return Err(Error::invalid(format!(
            "rig file leg '{name}': from hip '{}' to '{tip_name}' is {} segment{}; a leg needs at least two",
            leg.hip,
            chain.len() - 1,
            if chain.len() == 2 { "" } else { "s" }
        )));
    }
    let toe = match &leg.toe {
        Some(t) => {
            let toe = find(sk, name, "toe", t)?;
            if sk.chain(ankle, toe).is_none() {
                return Err(Error::invalid(format!(
                    "rig file leg '{name}': the toe '{t}' is not the ankle '{}' or below it",
                    leg.ankle
                )));
            }
            Some(toe)
        }
        None => None,
    };
    Ok(Joints {
        chain,
        chain_tip,
        ankle,
        toe,
    })
}

/// Legs must not share chain or foot joints: IK would fight over them.
fn check_disjoint(specs: &[LegSpec], joints: &[Joints], sk: &Skeleton) -> Result<(), Error> {
    let used = |j: &Joints| {
        let mut v = j.chain.clone();
        if j.ankle != j.chain_tip {
            v.push(j.ankle);
        }
        v
    };
    for (i, a) in joints.iter().enumerate() {
        let mine = used(a);
        for (k, b) in joints.iter().enumerate().take(i) {
            if let Some(&shared) = used(b).iter().find(|j| mine.contains(j)) {
                return Err(Error::invalid(format!(
                    "rig file legs '{}' and '{}' share the joint '{}'",
                    specs[k].name,
                    specs[i].name,
                    sk.joint(shared).name
                )));
            }
        }
    }
    Ok(())
}

/// A joint by exact name, or an error suggesting close names.
fn find(sk: &Skeleton, leg: &str, field: &str, joint: &str) -> Result<JointIndex, Error> {
    if let Some(j) = sk.find(joint) {
        return Ok(j);
    }
    let close = similar_names(sk, joint);
    let hint = if close.is_empty() {
        "no joint has a similar name".to_string()
    } else {
        format!(
            "did you mean {}?",
            close
                .iter()
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    Err(Error::invalid(format!(
        "rig file leg '{leg}': {field} joint '{joint}' is not in the skeleton ({} joints); {hint}",
        sk.len()
    )))
}

/// Names longer than this are not compared (edit distance is quadratic).
const MAX_COMPARED_NAME: usize = 128;

/// Up to three joint names close to `wanted`: case-insensitive edit
/// distance within a third of its length (at least 2), or containing it.
fn similar_names<'a>(sk: &'a Skeleton, wanted: &str) -> Vec<&'a str> {
    let w: Vec<char> = wanted.to_lowercase().chars().collect();
    if w.is_empty() || w.len() > MAX_COMPARED_NAME {
        return Vec::new();
    }
    let limit = (w.len() / 3).max(2);
    let mut scored: Vec<(usize, usize, &str)> = Vec::new();
    for (i, j) in sk.joints().iter().enumerate() {
        let n: Vec<char> = j.name.to_lowercase().chars().collect();
        if n.len() > MAX_COMPARED_NAME {
            continue;
        }
        let d = edit_distance(&w, &n);
        let contains = n.windows(w.len()).any(|s| s == w.as_slice())
            || (n.len() >= 3 && w.windows(n.len()).any(|s| s == n.as_slice()));
        if d <= limit || contains {
            scored.push((if contains { 0 } else { d }, i, &j.name));
        }
    }
    scored.sort();
    scored.into_iter().take(3).map(|(_, _, n)| n).collect()
}

/// Levenshtein distance.
fn edit_distance(a: &[char], b: &[char]) -> usize {
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (k, cb) in b.iter().enumerate() {
            let up = row[k + 1];
            row[k + 1] = (up + 1).min(row[k] + 1).min(diag + usize::from(ca != cb));
            diag = up;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_edits() {
        let c = |s: &str| s.chars().collect::<Vec<_>>();
        assert_eq!(edit_distance(&c("thigh_l"), &c("thigh_l")), 0);
        assert_eq!(edit_distance(&c("thigh_l"), &c("thigh_r")), 1);
        assert_eq!(edit_distance(&c("foot"), &c("fot")), 1);
        assert_eq!(edit_distance(&c(""), &c("abc")), 3);
    }

    #[test]
    fn validation_rejects_bad_numbers_and_names() {
        let leg = |name: &str| LegSpec {
            name: name.into(),
            hip: "h".into(),
            ankle: "a".into(),
            toe: None,
            chain_tip: None,
            heel_offset: None,
            toe_tip_offset: None,
            foot_length: None,
            foot_width: None,
        };
        let ok = RigFile {
            groups: Vec::new(),
            ground_height: None,
            legs: vec![leg("a"), leg("b")],
        };
        assert!(ok.validate().is_ok());
        let mut dup = ok.clone();
        dup.legs[1].name = "a".into();
        assert!(dup
            .validate()
            .unwrap_err()
            .to_string()
            .contains("two legs named 'a'"));
        let mut neg = ok.clone();
        neg.legs[0].foot_width = Some(-1.0);
        assert!(neg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("foot_width"));
        let mut inf = ok.clone();
        inf.legs[0].heel_offset = Some([0.0, f32::INFINITY, 0.0]);
        assert!(inf.validate().is_err());
        let mut ground = ok.clone();
        ground.ground_height = Some(f32::NAN);
        assert!(ground.validate().is_err());
        let none = RigFile {
            groups: Vec::new(),
            ground_height: None,
            legs: Vec::new(),
        };
        assert!(none.validate().is_err());
        let many = RigFile {
            groups: Vec::new(),
            ground_height: None,
            legs: (0..=MAX_LEGS).map(|i| leg(&format!("l{i}"))).collect(),
        };
        assert!(many.validate().is_err());
    }
}
