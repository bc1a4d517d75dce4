//! A [`Model`] written as a GLB file (glTF 2.0 binary) with `gltf-json`.
//!
//! One node per joint with its rest TRS, one skin per [`Skin`](crate::Skin), one mesh per
//! [`Mesh`](crate::Mesh), one animation per [`Clip`](crate::Clip) with each track's keys and
//! interpolation as they are, so importing the result samples the same
//! poses. Pure: returns bytes, writes nothing. [`to_glb_with`] takes what
//! a [`Model`] cannot say ([`Options`]).

use crate::{Attachment, Error, Interpolation, Model, Property};
use gltf::json::{
    self as json,
    accessor::{ComponentType, GenericComponentType, Type},
    animation, buffer, material, mesh,
    validation::{Checked::Valid, USize64},
    Index,
};
use std::collections::{BTreeMap, HashMap};

/// Accumulates the binary chunk and the accessors that describe it.
struct Bin {
    data: Vec<u8>,
    root: json::Root,
}

impl Bin {
    fn view(&mut self, bytes: &[u8], target: Option<buffer::Target>) -> Index<buffer::View> {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        self.root.push(buffer::View {
            buffer: Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// A float accessor; `with_bounds` adds min/max (required for
    /// positions and animation inputs).
    fn floats(
        &mut self,
        values: &[f32],
        ty: Type,
        with_bounds: bool,
        target: Option<buffer::Target>,
    ) -> Index<json::Accessor> {
        let n = ty.multiplicity();
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let (min, max) = if with_bounds {
            let mut lo = vec![f32::INFINITY; n];
            let mut hi = vec![f32::NEG_INFINITY; n];
            for e in values.chunks_exact(n) {
                for k in 0..n {
                    lo[k] = lo[k].min(e[k]);
                    hi[k] = hi[k].max(e[k]);
                }
            }
            (Some(json::Value::from(lo)), Some(json::Value::from(hi)))
        } else {
            (None, None)
        };
        let view = self.view(&bytes, target);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64((values.len() / n) as u64),
            component_type: Valid(GenericComponentType(ComponentType::F32)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn ints(
        &mut self,
        bytes: Vec<u8>,
        count: usize,
        ct: ComponentType,
        ty: Type,
        target: buffer::Target,
    ) -> Index<json::Accessor> {
        let view = self.view(&bytes, Some(target));
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(GenericComponentType(ct)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        })
    }
}

/// What the file should say beyond the [`Model`] itself.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// Materials (indices into `Model::materials`) drawn from both sides:
    /// a terrain or level mesh is a surface, not a closed solid, and its
    /// triangles need not all wind towards the viewer.
    pub double_sided: Vec<usize>,
}

/// Serialises `model` as GLB bytes.
pub fn to_glb(model: &Model) -> Result<Vec<u8>, Error> {
    to_glb_with(model, &Options::default())
}

/// Serialises `model` as GLB bytes, with `options`.
pub fn to_glb_with(model: &Model, options: &Options) -> Result<Vec<u8>, Error> {
    if let Some(&bad) = options
        .double_sided
        .iter()
        .find(|&&m| m >= model.materials.len())
    {
        return Err(Error::invalid(format!(
            "material {bad} is to be double-sided, but there are {}",
            model.materials.len()
        )));
    }
    let mut bin = Bin {
        data: Vec::new(),
        root: json::Root::default(),
    };
    bin.root.asset = json::Asset {
        copyright: None,
        extensions: None,
        extras: Default::default(),
        generator: Some(format!("footfall {}", env!("CARGO_PKG_VERSION"))),
        min_version: None,
        version: "2.0".into(),
    };

    // Joints: node i is joint i.
    let sk = &model.skeleton;
    for j in sk.joints() {
        bin.root.push(json::Node {
            name: Some(j.name.clone()),
            translation: Some(j.rest.translation.to_array()),
            rotation: Some(json::scene::UnitQuaternion(j.rest.rotation.to_array())),
            scale: Some(j.rest.scale.to_array()),
            ..Default::default()
        });
    }
    let mut scene_roots: Vec<Index<json::Node>> = Vec::new();
    for (i, j) in sk.joints().iter().enumerate() {
        match j.parent {
            Some(p) => bin.root.nodes[p as usize]
                .children
                .get_or_insert_with(Vec::new)
                .push(Index::new(i as u32)),
            None => scene_roots.push(Index::new(i as u32)),
        }
    }

    for s in &model.skins {
        let ibm: Vec<f32> = s
            .inverse_bind
            .iter()
            .flat_map(|m| m.to_cols_array())
            .collect();
        let acc = bin.floats(&ibm, Type::Mat4, false, None);
        bin.root.push(json::Skin {
            extensions: None,
            extras: Default::default(),
            inverse_bind_matrices: Some(acc),
            joints: s.joints.iter().map(|&j| Index::new(j as u32)).collect(),
            name: s.name.clone(),
            skeleton: None,
        });
    }

    write_images_and_materials(model, &mut bin)?;
    for &m in &options.double_sided {
        bin.root.materials[m].double_sided = true;
    }
    write_meshes(model, &mut bin, &mut scene_roots)?;
    write_animations(model, &mut bin);

    let scene = bin.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: scene_roots,
    });
    bin.root.scene = Some(scene);
    while bin.data.len() % 4 != 0 {
        bin.data.push(0);
    }
    bin.root.push(json::Buffer {
        byte_length: USize64(bin.data.len() as u64),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });

    let json = bin
        .root
        .to_vec()
        .map_err(|e| Error::invalid(format!("serialising glTF JSON: {e}")))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0, // recomputed by to_vec
        },
        json: json.into(),
        bin: Some(bin.data.into()),
    };
    glb.to_vec()
        .map_err(|e| Error::invalid(format!("writing GLB: {e}")))
}

fn write_images_and_materials(model: &Model, bin: &mut Bin) -> Result<(), Error> {
    for (i, img) in model.images.iter().enumerate() {
        let img = crate::image::portable(i, img)?;
        let view = bin.view(&img.bytes, None);
        bin.root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType(img.mime_type.clone())),
            name: img.name.clone(),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        let source = Index::new((bin.root.images.len() - 1) as u32);
        bin.root.push(json::Texture {
            name: None,
            sampler: None,
            source,
            extensions: None,
            extras: Default::default(),
        });
    }
    for m in &model.materials {
        bin.root.push(json::Material {
            name: m.name.clone(),
            pbr_metallic_roughness: material::PbrMetallicRoughness {
                base_color_factor: material::PbrBaseColorFactor(m.base_color),
                base_color_texture: m.base_color_texture.map(|t| json::texture::Info {
                    index: Index::new(t as u32),
                    tex_coord: 0,
                    extensions: None,
                    extras: Default::default(),
                }),
                metallic_factor: material::StrengthFactor(0.0),
                roughness_factor: material::StrengthFactor(0.8),
                ..Default::default()
            },
            ..Default::default()
        });
    }
    Ok(())
}

/// Meshes rigidly attached to a joint become primitives of that joint's own
/// node (as importers produce them), so export → import adds no nodes;
/// skinned and static meshes get a node each.
fn write_meshes(
    model: &Model,
    bin: &mut Bin,
    scene_roots: &mut Vec<Index<json::Node>>,
) -> Result<(), Error> {
    let mut joint_prims: BTreeMap<u16, (Option<String>, Vec<mesh::Primitive>)> = BTreeMap::new();
    for m in &model.meshes {
        let prim = write_primitive(m, bin)?;
        match m.attachment {
            Attachment::Joint(j) => {
                if j as usize >= model.skeleton.len() {
                    return Err(Error::invalid(format!(
                        "mesh {:?} is attached to joint {j}, outside the skeleton",
                        m.name
                    )));
                }
                let e = joint_prims
                    .entry(j)
                    .or_insert_with(|| (m.name.clone(), Vec::new()));
                e.1.push(prim);
            }
            Attachment::Skin(s) => {
                if s >= model.skins.len() {
                    return Err(Error::invalid(format!(
                        "mesh {:?} uses skin {s}, but there are {}",
                        m.name,
                        model.skins.len()
                    )));
                }
                let mesh = push_mesh(bin, m.name.clone(), vec![prim]);
                let node = json::Node {
                    name: m.name.clone(),
                    mesh: Some(mesh),
                    skin: Some(Index::new(s as u32)),
                    ..Default::default()
                };
                scene_roots.push(bin.root.push(node));
            }
            Attachment::Static(mat) => {
                let mesh = push_mesh(bin, m.name.clone(), vec![prim]);
                let node = json::Node {
                    name: m.name.clone(),
                    mesh: Some(mesh),
                    // Identity is the default; writing it is noise.
                    matrix: (mat != glam::Mat4::IDENTITY).then(|| mat.to_cols_array()),
                    ..Default::default()
                };
                scene_roots.push(bin.root.push(node));
            }
        }
    }
    for (j, (name, prims)) in joint_prims {
        let mesh = push_mesh(bin, name, prims);
        bin.root.nodes[j as usize].mesh = Some(mesh);
    }
    Ok(())
}

fn push_mesh(
    bin: &mut Bin,
    name: Option<String>,
    primitives: Vec<mesh::Primitive>,
) -> Index<json::Mesh> {
    bin.root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name,
        primitives,
        weights: None,
    })
}

fn write_primitive(m: &crate::Mesh, bin: &mut Bin) -> Result<mesh::Primitive, Error> {
    use buffer::Target::{ArrayBuffer, ElementArrayBuffer};
    let n = m.positions.len();
    let flat3 = |v: &[glam::Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
    let mut attributes = BTreeMap::new();
    let pos = bin.floats(&flat3(&m.positions), Type::Vec3, true, Some(ArrayBuffer));
    attributes.insert(Valid(mesh::Semantic::Positions), pos);
    if m.normals.len() == n {
        let a = bin.floats(&flat3(&m.normals), Type::Vec3, false, Some(ArrayBuffer));
        attributes.insert(Valid(mesh::Semantic::Normals), a);
    }
    if m.uvs.len() == n {
        let uv: Vec<f32> = m.uvs.iter().flat_map(|p| p.to_array()).collect();
        let a = bin.floats(&uv, Type::Vec2, false, Some(ArrayBuffer));
        attributes.insert(Valid(mesh::Semantic::TexCoords(0)), a);
    }
    if let Attachment::Skin(_) = m.attachment {
        if m.joints.len() != n || m.weights.len() != n {
            return Err(Error::invalid(format!(
                "mesh {:?} is skinned but has {} joint and {} weight entries for {n} vertices",
                m.name,
                m.joints.len(),
                m.weights.len(),
            )));
        }
        let jb: Vec<u8> = m
            .joints
            .iter()
            .flatten()
            .flat_map(|j| j.to_le_bytes())
            .collect();
        let ja = bin.ints(jb, n, ComponentType::U16, Type::Vec4, ArrayBuffer);
        attributes.insert(Valid(mesh::Semantic::Joints(0)), ja);
        let w: Vec<f32> = m.weights.iter().flatten().copied().collect();
        let wa = bin.floats(&w, Type::Vec4, false, Some(ArrayBuffer));
        attributes.insert(Valid(mesh::Semantic::Weights(0)), wa);
    }
    if let Some(bad) = m.indices.iter().find(|&&i| i as usize >= n) {
        return Err(Error::invalid(format!(
            "mesh {:?} has index {bad} for {n} vertices",
            m.name
        )));
    }
    let ib: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let indices = bin.ints(
        ib,
        m.indices.len(),
        ComponentType::U32,
        Type::Scalar,
        ElementArrayBuffer,
    );
    Ok(mesh::Primitive {
        attributes,
        extensions: None,
        extras: Default::default(),
        indices: Some(indices),
        material: m.material.map(|i| Index::new(i as u32)),
        mode: Valid(mesh::Mode::Triangles),
        targets: None,
    })
}

fn write_animations(model: &Model, bin: &mut Bin) {
    for clip in &model.clips {
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        // Tracks keyed at the same instants share one input accessor.
        let mut inputs: HashMap<Vec<u32>, Index<json::Accessor>> = HashMap::new();
        for track in clip.tracks() {
            let key: Vec<u32> = track.times().iter().map(|t| t.to_bits()).collect();
            let input = *inputs
                .entry(key)
                .or_insert_with(|| bin.floats(track.times(), Type::Scalar, true, None));
            let ty = if track.property() == Property::Rotation {
                Type::Vec4
            } else {
                Type::Vec3
            };
            let output = bin.floats(track.values(), ty, false, None);
            samplers.push(animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(match track.interpolation() {
                    Interpolation::Step => animation::Interpolation::Step,
                    Interpolation::Linear => animation::Interpolation::Linear,
                    Interpolation::CubicSpline => animation::Interpolation::CubicSpline,
                }),
                output,
            });
            channels.push(animation::Channel {
                sampler: Index::new((samplers.len() - 1) as u32),
                target: animation::Target {
                    extensions: None,
                    extras: Default::default(),
                    node: Index::new(track.joint() as u32),
                    path: Valid(match track.property() {
                        Property::Translation => animation::Property::Translation,
                        Property::Rotation => animation::Property::Rotation,
                        Property::Scale => animation::Property::Scale,
                    }),
                },
                extensions: None,
                extras: Default::default(),
            });
        }
        bin.root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels,
            name: Some(clip.name.clone()),
            samplers,
        });
    }
}
