//! A character model as the viewer holds it: the analysed `Locomotion`
//! (its skeleton, meshes and materials are what is drawn) and the wire
//! `Layout` built from it, which is checked against the server's.

use footfall::{
    params::Params,
    rig::detect::detect,
    solver::Locomotion,
    wire::{Layout, LayoutInfo},
    Error, Model,
};
use std::sync::Arc;

pub struct Asset {
    pub name: String,
    pub loco: Arc<Locomotion>,
    pub layout: Layout,
}

impl Asset {
    /// A built-in character, set up exactly as the server's demo world sets
    /// it up (`world::demo::builtin`), so the layouts agree.
    pub fn builtin(name: &str) -> Result<Self, Error> {
        Self::new(name, Arc::new(footfall::world::demo::builtin(name)?))
    }

    /// An uploaded model from its GLB bytes (`GET /api/v1/models/{id}/glb`):
    /// imported, legs detected and analysed as the server does with uploads.
    pub fn from_glb(name: &str, bytes: &[u8]) -> Result<Self, Error> {
        let model = footfall::import::gltf::import_slice(bytes)?;
        let rig = detect(&model)?;
        let loco = Locomotion::analyse(Arc::new(model), rig, &Params::default())?;
        Self::new(name, Arc::new(loco))
    }

    pub fn new(name: &str, loco: Arc<Locomotion>) -> Result<Self, Error> {
        let layout = Layout::new(&loco)?;
        Ok(Self {
            name: name.to_owned(),
            loco,
            layout,
        })
    }

    pub fn model(&self) -> &Model {
        &self.loco.model
    }

    /// Whether this asset is the model the server described: a mismatch
    /// means frames of it cannot be decoded.
    pub fn check(&self, info: &LayoutInfo) -> Result<(), Error> {
        self.layout.check(info)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A built-in set up in the viewer has the layout the server's demo
    /// world announces, and an exported-then-imported built-in (what the
    /// server's `/glb` endpoint serves) draws the same skeleton.
    #[test]
    fn builtin_layout_matches_the_demo_world() {
        let (world, slots) = footfall::world::demo::world(0).unwrap();
        for (name, slot) in &slots {
            let a = Asset::builtin(name).unwrap();
            let server = Layout::new(&world.models()[*slot]).unwrap();
            a.check(&server.info()).unwrap();
        }
        let a = Asset::builtin("biped").unwrap();
        let glb = footfall::export::to_glb(a.model()).unwrap();
        let back = footfall::import::gltf::import_slice(&glb).unwrap();
        assert_eq!(back.skeleton.len(), a.model().skeleton.len());
    }
}
