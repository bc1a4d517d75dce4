//! Joints, their hierarchy and rest transforms.
//!
//! The invariant that makes every later pass a single flat loop: a joint's
//! parent always comes before it (`parent < index`). [`Skeleton::new`]
//! checks it, so no other code has to.

use crate::{Error, Transform};
use serde::{Deserialize, Serialize};

/// Index of a joint in its [`Skeleton`].
pub type JointIndex = u16;

/// Most joints a skeleton may have. Far above any real rig (a detailed
/// human with fingers and face is ~200); it bounds what hostile files can
/// make us allocate.
pub const MAX_JOINTS: usize = 4096;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    pub name: String,
    pub parent: Option<JointIndex>,
    /// Local transform in the rest (bind) pose.
    pub rest: Transform,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Joint>", into = "Vec<Joint>")]
pub struct Skeleton {
    joints: Vec<Joint>,
}

impl Skeleton {
    /// Builds a skeleton, checking that parents precede children, that
    /// there is at least one joint, and that rest transforms are finite.
    pub fn new(joints: Vec<Joint>) -> Result<Self, Error> {
        if joints.is_empty() {
            return Err(Error::invalid("skeleton has no joints"));
        }
        if joints.len() > MAX_JOINTS {
            return Err(Error::invalid(format!(
                "skeleton has {} joints, more than the limit of {MAX_JOINTS}",
                joints.len()
            )));
        }
        for (i, j) in joints.iter().enumerate() {
            if let Some(p) = j.parent {
                if p as usize >= i {
                    return Err(Error::invalid(format!(
                        "joint {i} ('{}') has parent {p}, which does not come before it",
                        j.name
                    )));
                }
            }
            if !j.rest.is_finite() {
                return Err(Error::invalid(format!(
                    "joint {i} ('{}') has a non-finite rest transform",
                    j.name
                )));
            }
        }
        Ok(Self { joints })
    }

    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    pub fn joint(&self, i: JointIndex) -> &Joint {
        &self.joints[i as usize]
    }

    pub fn parent(&self, i: JointIndex) -> Option<JointIndex> {
        self.joints[i as usize].parent
    }

    /// Index of the first joint with this exact name.
    pub fn find(&self, name: &str) -> Option<JointIndex> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .map(|i| i as JointIndex)
    }

    /// Children of a joint, in index order.
    pub fn children(&self, i: JointIndex) -> impl Iterator<Item = JointIndex> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == Some(i))
            .map(|(c, _)| c as JointIndex)
    }

    /// Joints from `ancestor` down to `joint` inclusive, or `None` when
    /// `ancestor` is not above `joint`.
    pub fn chain(&self, ancestor: JointIndex, joint: JointIndex) -> Option<Vec<JointIndex>> {
        let mut chain = vec![joint];
        let mut cur = joint;
        while cur != ancestor {
            cur = self.parent(cur)?;
            chain.push(cur);
        }
        chain.reverse();
        Some(chain)
    }

    /// Depth of each joint in the hierarchy (roots are 0).
    pub fn depth(&self, i: JointIndex) -> usize {
        let mut d = 0;
        let mut cur = i;
        while let Some(p) = self.parent(cur) {
            d += 1;
            cur = p;
        }
        d
    }

    pub fn rest_pose(&self) -> crate::Pose {
        crate::Pose::from_locals(self.joints.iter().map(|j| j.rest).collect())
    }
}

impl TryFrom<Vec<Joint>> for Skeleton {
    type Error = Error;
    fn try_from(joints: Vec<Joint>) -> Result<Self, Error> {
        Self::new(joints)
    }
}

impl From<Skeleton> for Vec<Joint> {
    fn from(s: Skeleton) -> Self {
        s.joints
    }
}
