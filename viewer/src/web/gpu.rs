//! WebGL2: the program, meshes uploaded once per model, textures decoded
//! by the browser, the per-frame bone texture, and drawing a `DrawList`.

use super::shaders;
use crate::{markers, scene::DrawList, vertex};
use footfall::{Mesh, Model};
use glam::{Mat4, Vec3};
use std::{cell::RefCell, collections::HashMap, rc::Rc};
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{
    WebGl2RenderingContext as Gl, WebGlProgram, WebGlTexture, WebGlUniformLocation,
    WebGlVertexArrayObject,
};

/// One mesh on the GPU.
struct GpuMesh {
    vao: WebGlVertexArrayObject,
    count: i32,
    color: [f32; 4],
    /// Index into the model's images (its texture, once decoded).
    image: Option<usize>,
}

/// What one frame's drawing reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct Drawn {
    /// Milliseconds the bone texture upload took.
    pub upload_ms: f64,
    /// Meshes drawn with their glTF base colour texture.
    pub textured: u32,
}

/// Textures put on the GPU so far: decoded by the browser (PNG, JPEG,
/// WebP), or by the page itself (KTX2, which browsers do not read).
#[derive(Default)]
pub struct TexturesLoaded {
    pub by_browser: std::cell::Cell<u32>,
    pub in_page: std::cell::Cell<u32>,
}

/// One model's meshes and textures (shared by every character of it).
pub struct GpuModel {
    meshes: Vec<GpuMesh>,
    /// Filled in as the browser decodes the images.
    textures: Rc<RefCell<HashMap<usize, WebGlTexture>>>,
}

struct Uniforms {
    view_projection: Option<WebGlUniformLocation>,
    bones: Option<WebGlUniformLocation>,
    row: Option<WebGlUniformLocation>,
    color: Option<WebGlUniformLocation>,
    texture: Option<WebGlUniformLocation>,
    grid: Option<WebGlUniformLocation>,
    eye: Option<WebGlUniformLocation>,
}

pub struct Gpu {
    pub gl: Gl,
    program: WebGlProgram,
    u: Uniforms,
    bones: WebGlTexture,
    white: WebGlTexture,
    /// By model name, so a reconnect reuses the uploads.
    models: HashMap<String, Rc<GpuModel>>,
    pub textures_loaded: Rc<TexturesLoaded>,
    terrain: Option<GpuMesh>,
    /// The footprint slab, once per colour: footprint, next.
    markers: Vec<GpuMesh>,
}

fn compile(gl: &Gl, kind: u32, src: &str) -> Result<web_sys::WebGlShader, String> {
    let s = gl.create_shader(kind).ok_or("cannot create a shader")?;
    gl.shader_source(&s, src);
    gl.compile_shader(&s);
    if gl
        .get_shader_parameter(&s, Gl::COMPILE_STATUS)
        .as_bool()
        .unwrap_or(false)
    {
        Ok(s)
    } else {
        Err(format!(
            "shader: {}",
            gl.get_shader_info_log(&s).unwrap_or_default()
        ))
    }
}

impl Gpu {
    pub fn new(gl: Gl) -> Result<Self, String> {
        let vs = compile(&gl, Gl::VERTEX_SHADER, shaders::VERTEX)?;
        let fs = compile(&gl, Gl::FRAGMENT_SHADER, shaders::FRAGMENT)?;
        let program = gl.create_program().ok_or("cannot create a program")?;
        gl.attach_shader(&program, &vs);
        gl.attach_shader(&program, &fs);
        gl.link_program(&program);
        if !gl
            .get_program_parameter(&program, Gl::LINK_STATUS)
            .as_bool()
            .unwrap_or(false)
        {
            return Err(format!(
                "link: {}",
                gl.get_program_info_log(&program).unwrap_or_default()
            ));
        }
        let loc = |n: &str| gl.get_uniform_location(&program, n);
        let u = Uniforms {
            view_projection: loc("u_view_projection"),
            bones: loc("u_bones"),
            row: loc("u_row"),
            color: loc("u_color"),
            texture: loc("u_texture"),
            grid: loc("u_grid"),
            eye: loc("u_eye"),
        };
        let bones = gl.create_texture().ok_or("cannot create a texture")?;
        gl.bind_texture(Gl::TEXTURE_2D, Some(&bones));
        for p in [Gl::TEXTURE_MIN_FILTER, Gl::TEXTURE_MAG_FILTER] {
            gl.tex_parameteri(Gl::TEXTURE_2D, p, Gl::NEAREST as i32);
        }
        let white = gl.create_texture().ok_or("cannot create a texture")?;
        gl.bind_texture(Gl::TEXTURE_2D, Some(&white));
        gl.tex_image_2d_with_i32_and_i32_and_i32_and_format_and_type_and_opt_u8_array(
            Gl::TEXTURE_2D,
            0,
            Gl::RGBA8 as i32,
            1,
            1,
            0,
            Gl::RGBA,
            Gl::UNSIGNED_BYTE,
            Some(&[255, 255, 255, 255]),
        )
        .map_err(|e| format!("{e:?}"))?;
        gl.enable(Gl::DEPTH_TEST);
        let mut gpu = Self {
            gl,
            program,
            u,
            bones,
            white,
            models: HashMap::new(),
            textures_loaded: Rc::default(),
            terrain: None,
            markers: Vec::new(),
        };
        let cube = markers::cube();
        for kind in markers::Kind::ALL {
            let m = gpu.upload(&cube, kind.colour(), None)?;
            gpu.markers.push(m);
        }
        Ok(gpu)
    }

    fn upload(
        &self,
        mesh: &Mesh,
        color: [f32; 4],
        image: Option<usize>,
    ) -> Result<GpuMesh, String> {
        let gl = &self.gl;
        let data = vertex::interleave(mesh);
        let vao = gl.create_vertex_array().ok_or("cannot create a VAO")?;
        gl.bind_vertex_array(Some(&vao));
        let vbo = gl.create_buffer().ok_or("cannot create a buffer")?;
        gl.bind_buffer(Gl::ARRAY_BUFFER, Some(&vbo));
        // SAFETY: the view is used at once, before anything can allocate
        // in (and so move) wasm memory.
        unsafe {
            let view = js_sys::Float32Array::view(&data);
            gl.buffer_data_with_array_buffer_view(Gl::ARRAY_BUFFER, &view, Gl::STATIC_DRAW);
        }
        let stride = (vertex::FLOATS_PER_VERTEX * 4) as i32;
        let attrs = [
            (0, 3, vertex::offset::POSITION),
            (1, 3, vertex::offset::NORMAL),
            (2, 2, vertex::offset::UV),
            (3, 4, vertex::offset::JOINTS),
            (4, 4, vertex::offset::WEIGHTS),
        ];
        for (i, n, off) in attrs {
            gl.enable_vertex_attrib_array(i);
            gl.vertex_attrib_pointer_with_i32(i, n, Gl::FLOAT, false, stride, off as i32);
        }
        let ibo = gl.create_buffer().ok_or("cannot create a buffer")?;
        gl.bind_buffer(Gl::ELEMENT_ARRAY_BUFFER, Some(&ibo));
        unsafe {
            let view = js_sys::Uint32Array::view(&mesh.indices);
            gl.buffer_data_with_array_buffer_view(Gl::ELEMENT_ARRAY_BUFFER, &view, Gl::STATIC_DRAW);
        }
        gl.bind_vertex_array(None);
        Ok(GpuMesh {
            vao,
            count: mesh.indices.len() as i32,
            color,
            image,
        })
    }

    /// Uploads `model` under `name` unless it is there already.
    pub fn model(&mut self, name: &str, model: &Model) -> Result<Rc<GpuModel>, String> {
        if let Some(m) = self.models.get(name) {
            return Ok(m.clone());
        }
        let mut meshes = Vec::new();
        for mesh in &model.meshes {
            let mat = mesh.material.and_then(|i| model.materials.get(i));
            let color = mat.map_or([0.8, 0.8, 0.8, 1.0], |m| m.base_color);
            let image = mat
                .and_then(|m| m.base_color_texture)
                .filter(|&i| i < model.images.len());
            meshes.push(self.upload(mesh, color, image)?);
        }
        let textures = Rc::new(RefCell::new(HashMap::new()));
        for (i, img) in model.images.iter().enumerate() {
            if !meshes.iter().any(|m| m.image == Some(i)) {
                continue;
            }
            match footfall::import::gltf::sniff_image(&img.bytes).unwrap_or(&img.mime_type) {
                // Browsers do not read KTX2: transcode it here.
                "image/ktx2" => match footfall::image::decode(i, img) {
                    Ok(rgba) => {
                        if let Some(tex) = upload_rgba(&self.gl, &rgba) {
                            textures.borrow_mut().insert(i, tex);
                            let n = &self.textures_loaded.in_page;
                            n.set(n.get() + 1);
                        }
                    }
                    Err(e) => web_sys::console::warn_1(&JsValue::from_str(&e.to_string())),
                },
                mime => self.decode_image(i, &img.bytes, mime, textures.clone()),
            }
        }
        let m = Rc::new(GpuModel { meshes, textures });
        self.models.insert(name.to_owned(), m.clone());
        Ok(m)
    }

    /// Has the browser decode an image (PNG, JPEG or WebP) and uploads it as an
    /// sRGB texture when done; until then the mesh is drawn untextured.
    fn decode_image(
        &self,
        index: usize,
        bytes: &[u8],
        mime: &str,
        into: Rc<RefCell<HashMap<usize, WebGlTexture>>>,
    ) {
        let gl = self.gl.clone();
        let loaded = self.textures_loaded.clone();
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
        let opts = web_sys::BlobPropertyBag::new();
        opts.set_type(mime);
        let Ok(blob) = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &opts) else {
            return;
        };
        let Some(window) = web_sys::window() else {
            return;
        };
        let Ok(promise) = window.create_image_bitmap_with_blob(&blob) else {
            return;
        };
        wasm_bindgen_futures::spawn_local(async move {
            let Ok(bitmap) = wasm_bindgen_futures::JsFuture::from(promise).await else {
                web_sys::console::warn_1(&JsValue::from_str("a model texture did not decode"));
                return;
            };
            let bitmap: web_sys::ImageBitmap = bitmap.unchecked_into();
            let upload = |gl: &Gl| {
                gl.tex_image_2d_with_u32_and_u32_and_image_bitmap(
                    Gl::TEXTURE_2D,
                    0,
                    Gl::SRGB8_ALPHA8 as i32,
                    Gl::RGBA,
                    Gl::UNSIGNED_BYTE,
                    &bitmap,
                )
            };
            if let Some(tex) = upload_texture(&gl, upload) {
                into.borrow_mut().insert(index, tex);
                loaded.by_browser.set(loaded.by_browser.get() + 1);
            }
        });
    }

    pub fn set_terrain(&mut self, mesh: &Mesh) -> Result<(), String> {
        self.terrain = Some(self.upload(mesh, [0.55, 0.6, 0.5, 1.0], None)?);
        Ok(())
    }

    /// Draws the terrain and `list` (whose models are `models[item.asset]`)
    /// from `eye` with `view_projection`, into a `w` × `h` canvas.
    pub fn draw(
        &self,
        w: i32,
        h: i32,
        view_projection: Mat4,
        eye: Vec3,
        list: &DrawList,
        terrain_row: Option<u32>,
        models: &HashMap<u32, Rc<GpuModel>>,
    ) -> Drawn {
        let gl = &self.gl;
        let perf = web_sys::window().and_then(|w| w.performance());
        gl.viewport(0, 0, w, h);
        gl.clear_color(0.62, 0.72, 0.82, 1.0);
        gl.clear(Gl::COLOR_BUFFER_BIT | Gl::DEPTH_BUFFER_BIT);
        gl.use_program(Some(&self.program));
        gl.uniform_matrix4fv_with_f32_array(
            self.u.view_projection.as_ref(),
            false,
            &view_projection.to_cols_array(),
        );
        gl.uniform3fv_with_f32_array(self.u.eye.as_ref(), &eye.to_array());
        // The bone texture: rows of `width` matrices, 4 RGBA32F texels each.
        gl.active_texture(Gl::TEXTURE1);
        gl.bind_texture(Gl::TEXTURE_2D, Some(&self.bones));
        let rows = list.rows().max(1) as i32;
        let width = (list.width * 4) as i32;
        let t0 = perf.as_ref().map_or(0.0, |p| p.now());
        if !list.bones.is_empty() {
            // SAFETY: as in `upload`.
            unsafe {
                let view = js_sys::Float32Array::view(&list.bones);
                let _ = gl
                    .tex_image_2d_with_i32_and_i32_and_i32_and_format_and_type_and_opt_array_buffer_view(
                        Gl::TEXTURE_2D,
                        0,
                        Gl::RGBA32F as i32,
                        width,
                        rows,
                        0,
                        Gl::RGBA,
                        Gl::FLOAT,
                        Some(&view),
                    );
            }
        }
        let upload_ms = perf.as_ref().map_or(0.0, |p| p.now() - t0);
        let mut textured = 0;
        gl.uniform1i(self.u.bones.as_ref(), 1);
        gl.uniform1i(self.u.texture.as_ref(), 0);
        gl.active_texture(Gl::TEXTURE0);
        if let (Some(t), Some(row)) = (&self.terrain, terrain_row) {
            gl.uniform1i(self.u.grid.as_ref(), 1);
            self.draw_mesh(t, row, None);
        }
        gl.uniform1i(self.u.grid.as_ref(), 0);
        for item in &list.items {
            let Some(model) = models.get(&item.asset) else {
                continue;
            };
            let Some(mesh) = model.meshes.get(item.mesh) else {
                continue;
            };
            let textures = model.textures.borrow();
            let tex = mesh.image.and_then(|i| textures.get(&i));
            textured += u32::from(tex.is_some());
            self.draw_mesh(mesh, item.row, tex);
        }
        for &(kind, row) in &list.markers {
            if let Some(m) = self.markers.get(kind.index()) {
                self.draw_mesh(m, row, None);
            }
        }
        gl.bind_vertex_array(None);
        Drawn {
            upload_ms,
            textured,
        }
    }

    fn draw_mesh(&self, mesh: &GpuMesh, row: u32, texture: Option<&WebGlTexture>) {
        let gl = &self.gl;
        gl.bind_texture(Gl::TEXTURE_2D, Some(texture.unwrap_or(&self.white)));
        gl.uniform4fv_with_f32_array(self.u.color.as_ref(), &mesh.color);
        gl.uniform1i(self.u.row.as_ref(), row as i32);
        gl.bind_vertex_array(Some(&mesh.vao));
        gl.draw_elements_with_i32(Gl::TRIANGLES, mesh.count, Gl::UNSIGNED_INT, 0);
    }
}

/// An sRGB texture with mipmaps, its level 0 written by `upload`.
fn upload_texture(
    gl: &Gl,
    upload: impl FnOnce(&Gl) -> Result<(), JsValue>,
) -> Option<WebGlTexture> {
    let tex = gl.create_texture()?;
    gl.bind_texture(Gl::TEXTURE_2D, Some(&tex));
    upload(gl).ok()?;
    gl.generate_mipmap(Gl::TEXTURE_2D);
    gl.tex_parameteri(
        Gl::TEXTURE_2D,
        Gl::TEXTURE_MIN_FILTER,
        Gl::LINEAR_MIPMAP_LINEAR as i32,
    );
    Some(tex)
}

/// Pixels the page decoded itself, as a texture.
fn upload_rgba(gl: &Gl, image: &footfall::image::Rgba8) -> Option<WebGlTexture> {
    upload_texture(gl, |gl| {
        gl.tex_image_2d_with_i32_and_i32_and_i32_and_format_and_type_and_opt_u8_array(
            Gl::TEXTURE_2D,
            0,
            Gl::SRGB8_ALPHA8 as i32,
            image.width as i32,
            image.height as i32,
            0,
            Gl::RGBA,
            Gl::UNSIGNED_BYTE,
            Some(&image.pixels),
        )
    })
}
