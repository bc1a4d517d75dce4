//! What the page reports about itself: `window.footfall` for tests and
//! scripts, and the status line a visitor reads (errors in words).

use glam::Vec3;
use wasm_bindgen::JsValue;

#[derive(Default)]
pub struct Status {
    pub webgl2: bool,
    pub mode: &'static str,
    pub connected: bool,
    pub frames_drawn: u64,
    pub frames_received: u64,
    pub reconnects: u32,
    pub tick: u64,
    pub characters: usize,
    pub own_character: Option<u32>,
    pub own_position: Option<Vec3>,
    pub following: Option<u32>,
    /// Per-frame work in wasm (input, decode, interpolate, pose, upload,
    /// draw calls), smoothed, ms.
    pub work_ms: f64,
    pub error: Option<String>,
}

fn set(o: &js_sys::Object, k: &str, v: JsValue) {
    let _ = js_sys::Reflect::set(o, &JsValue::from_str(k), &v);
}

fn opt_u32(v: Option<u32>) -> JsValue {
    v.map_or(JsValue::NULL, |x| JsValue::from(x))
}

impl Status {
    /// Writes `window.footfall` and the status line.
    pub fn publish(&self) {
        let Some(window) = web_sys::window() else {
            return;
        };
        let o = js_sys::Object::new();
        set(&o, "webgl2", self.webgl2.into());
        set(&o, "mode", self.mode.into());
        set(&o, "connected", self.connected.into());
        set(&o, "framesDrawn", (self.frames_drawn as f64).into());
        set(&o, "framesReceived", (self.frames_received as f64).into());
        set(&o, "reconnects", self.reconnects.into());
        set(&o, "tick", (self.tick as f64).into());
        set(&o, "characters", (self.characters as u32).into());
        set(&o, "ownCharacter", opt_u32(self.own_character));
        set(&o, "following", opt_u32(self.following));
        set(&o, "workMs", self.work_ms.into());
        let pos = self.own_position.map_or(JsValue::NULL, |p| {
            js_sys::Array::of3(&p.x.into(), &p.y.into(), &p.z.into()).into()
        });
        set(&o, "ownPosition", pos);
        set(
            &o,
            "error",
            self.error
                .as_deref()
                .map_or(JsValue::NULL, JsValue::from_str),
        );
        set(&window, "footfall", o.into());
        if self.frames_drawn % 15 == 1 {
            self.show(&window);
        }
    }

    fn show(&self, window: &web_sys::Window) {
        let Some(el) = window
            .document()
            .and_then(|d| d.get_element_by_id("status"))
        else {
            return;
        };
        let line = match &self.error {
            Some(e) => format!("⚠ {e}"),
            None if self.mode == "offline" => format!(
                "offline · {} characters · tick {} · WASD drives your character · drag to turn the camera, wheel to zoom, click a character to follow it",
                self.characters, self.tick
            ),
            None if self.connected => format!(
                "connected · {} characters · tick {} · WASD drives your character · drag to turn the camera, wheel to zoom, click a character to follow it",
                self.characters, self.tick
            ),
            None => "connecting…".to_owned(),
        };
        el.set_text_content(Some(&line));
        let _ = el.set_attribute("class", if self.error.is_some() { "error" } else { "" });
    }
}

/// Shows a fatal error (no WebGL2, a panic) on the page and in
/// `window.footfall.error`.
pub fn fatal(webgl2: bool, message: &str) {
    let status = Status {
        webgl2,
        error: Some(message.to_owned()),
        frames_drawn: 1,
        ..Default::default()
    };
    status.publish();
}
