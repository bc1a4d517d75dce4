//! The browser entry point: find the canvas and WebGL2, wire the keyboard
//! and mouse, and run [`app::App::frame`] on every animation frame.

mod app;
mod gpu;
mod net;
mod overlay;
mod panel;
mod shaders;
mod status;

use app::{App, Dropped, Pointer};
use std::{cell::RefCell, rc::Rc};
use wasm_bindgen::{closure::Closure, prelude::wasm_bindgen, JsCast, JsValue};
use web_sys::{
    DragEvent, HtmlCanvasElement, HtmlInputElement, HtmlSelectElement, KeyboardEvent, MouseEvent,
    WebGl2RenderingContext, WheelEvent,
};

/// A press and release closer than this (pixels) is a click, not a drag.
const CLICK_SLOP: f32 = 4.0;

/// The crowd benchmark (`crate::replay`), in this page's wasm: records
/// `characters` wanderers for `ticks` ticks (untimed), then times the
/// page's per-frame work (decode, interpolate, predict our own, pose into
/// bone rows) on every recorded frame after the first `warmup`. Returns
/// `{characters, frames, meanMs, p50Ms, p95Ms, maxMs, boneFloats}`.
#[wasm_bindgen]
pub fn bench_crowd(characters: u32, ticks: u32, warmup: u32) -> Result<JsValue, JsValue> {
    let err = |e: footfall::Error| JsValue::from_str(&e.to_string());
    let perf = web_sys::window()
        .and_then(|w| w.performance())
        .ok_or("no performance clock")?;
    let rec = crate::replay::record(characters as usize, ticks as usize, 7).map_err(err)?;
    let mut replay = crate::replay::Replay::new(&rec.welcome).map_err(err)?;
    let mut times = Vec::with_capacity(rec.frames.len());
    for (i, f) in rec.frames.iter().enumerate() {
        let t0 = perf.now();
        replay.frame(f).map_err(err)?;
        if i >= warmup as usize {
            times.push(perf.now() - t0);
        }
    }
    if times.is_empty() {
        return Err("no frames timed: more ticks than warm-up needed".into());
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    let o = js_sys::Object::new();
    let set = |k: &str, v: f64| {
        let _ = js_sys::Reflect::set(&o, &JsValue::from_str(k), &JsValue::from(v));
    };
    set("characters", replay.characters() as f64);
    set("frames", times.len() as f64);
    set("meanMs", mean);
    set("p50Ms", at(0.5));
    set("p95Ms", at(0.95));
    set("maxMs", at(1.0));
    set("boneFloats", replay.bone_floats() as f64);
    Ok(o.into())
}

#[wasm_bindgen(start)]
pub fn start() -> Result<(), JsValue> {
    std::panic::set_hook(Box::new(|info| {
        let msg = format!("the viewer crashed: {info}");
        web_sys::console::error_1(&JsValue::from_str(&msg));
        status::fatal(true, &msg);
    }));
    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let canvas: HtmlCanvasElement = document
        .get_element_by_id("view")
        .ok_or("no #view canvas")?
        .dyn_into()?;
    let gl = match canvas.get_context("webgl2") {
        Ok(Some(ctx)) => ctx.dyn_into::<WebGl2RenderingContext>()?,
        _ => {
            status::fatal(false, "this browser has no WebGL2: the viewer cannot draw");
            return Ok(());
        }
    };
    let offline = window
        .location()
        .search()
        .unwrap_or_default()
        .trim_start_matches('?')
        .split('&')
        .any(|p| p == "offline" || p.starts_with("offline="));
    let gpu = match gpu::Gpu::new(gl) {
        Ok(g) => g,
        Err(e) => {
            status::fatal(true, &e);
            return Ok(());
        }
    };
    let app = match App::new(gpu, offline, Default::default()) {
        Ok(a) => Rc::new(RefCell::new(a)),
        Err(e) => {
            status::fatal(true, &e);
            return Ok(());
        }
    };
    let pointer = Rc::new(RefCell::new(Pointer::default()));
    listen(&window, &canvas, &pointer)?;
    run(window, canvas, app, pointer);
    Ok(())
}

fn on<E: JsCast + 'static>(
    target: &web_sys::EventTarget,
    name: &str,
    f: impl FnMut(E) + 'static,
) -> Result<(), JsValue> {
    let mut f = f;
    let c = Closure::<dyn FnMut(JsValue)>::new(move |e: JsValue| f(e.unchecked_into()));
    target.add_event_listener_with_callback(name, c.as_ref().unchecked_ref())?;
    c.forget(); // listeners live as long as the page
    Ok(())
}

fn listen(
    window: &web_sys::Window,
    canvas: &HtmlCanvasElement,
    pointer: &Rc<RefCell<Pointer>>,
) -> Result<(), JsValue> {
    for (name, down) in [("keydown", true), ("keyup", false)] {
        let p = pointer.clone();
        on(window, name, move |e: KeyboardEvent| {
            let mut p = p.borrow_mut();
            let code = e.code();
            if p.keys.set(&code, down) {
                e.prevent_default();
            } else if down && !e.repeat() {
                p.views.key(&code);
            }
        })?;
    }
    // Keys held while the page loses focus would stick.
    let p = pointer.clone();
    on(window, "blur", move |_: web_sys::Event| {
        p.borrow_mut().keys = Default::default()
    })?;
    let press = Rc::new(RefCell::new(None::<(f32, f32, f32)>));
    let (p, pr) = (pointer.clone(), press.clone());
    on(canvas, "mousedown", move |e: MouseEvent| {
        *pr.borrow_mut() = Some((e.offset_x() as f32, e.offset_y() as f32, 0.0));
        let _ = &p;
    })?;
    let (p, pr) = (pointer.clone(), press.clone());
    on(canvas, "mousemove", move |e: MouseEvent| {
        if e.buttons() & 1 == 1 {
            let (dx, dy) = (e.movement_x() as f32, e.movement_y() as f32);
            let mut p = p.borrow_mut();
            p.drag.0 += dx;
            p.drag.1 += dy;
            if let Some(start) = pr.borrow_mut().as_mut() {
                start.2 += dx.abs() + dy.abs();
            }
        }
    })?;
    let (p, pr) = (pointer.clone(), press);
    on(canvas, "mouseup", move |e: MouseEvent| {
        if let Some((_, _, moved)) = pr.borrow_mut().take() {
            if moved < CLICK_SLOP {
                p.borrow_mut().click = Some((e.offset_x() as f32, e.offset_y() as f32));
            }
        }
    })?;
    let p = pointer.clone();
    on(canvas, "wheel", move |e: WheelEvent| {
        e.prevent_default();
        p.borrow_mut().wheel += e.delta_y() as f32;
    })?;
    listen_panel(window, pointer)?;
    listen_drop(window, pointer)
}

/// The panel's view checkboxes and its clip <select>.
fn listen_panel(window: &web_sys::Window, pointer: &Rc<RefCell<Pointer>>) -> Result<(), JsValue> {
    let Some(doc) = window.document() else {
        return Ok(());
    };
    for (name, _) in crate::views::ALL {
        let Some(el) = doc.query_selector(&format!("input[data-view={name}]"))? else {
            continue;
        };
        let p = pointer.clone();
        on(&el, "change", move |e: web_sys::Event| {
            if let Some(input) = e
                .target()
                .and_then(|t| t.dyn_into::<HtmlInputElement>().ok())
            {
                p.borrow_mut().views.set(name, input.checked());
            }
        })?;
    }
    if let Some(el) = doc.get_element_by_id("clip") {
        let p = pointer.clone();
        on(&el, "change", move |e: web_sys::Event| {
            if let Some(s) = e
                .target()
                .and_then(|t| t.dyn_into::<HtmlSelectElement>().ok())
            {
                p.borrow_mut().clip = Some(s.value());
            }
        })?;
    }
    Ok(())
}

/// A file dropped anywhere on the page: its bytes, read, go to the app.
fn listen_drop(window: &web_sys::Window, pointer: &Rc<RefCell<Pointer>>) -> Result<(), JsValue> {
    // Without this the browser opens the file instead.
    on(window, "dragover", |e: DragEvent| e.prevent_default())?;
    let p = pointer.clone();
    on(window, "drop", move |e: DragEvent| {
        e.prevent_default();
        let file = e
            .data_transfer()
            .and_then(|d| d.files())
            .and_then(|f| f.get(0));
        let Some(file) = file else {
            p.borrow_mut().dropped.push(Dropped {
                name: None,
                size: 0,
                bytes: Err("no file".into()),
            });
            return;
        };
        let p = p.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let bytes = wasm_bindgen_futures::JsFuture::from(file.array_buffer())
                .await
                .map(|b| js_sys::Uint8Array::new(&b).to_vec())
                .map_err(|e| format!("the file could not be read: {e:?}"));
            p.borrow_mut().dropped.push(Dropped {
                name: Some(file.name()),
                size: file.size() as usize,
                bytes,
            });
        });
    })
}

/// The first connected gamepad's left stick (centred without one), and
/// whether there is a pad.
fn gamepad(window: &web_sys::Window) -> (crate::controls::Stick, bool) {
    let pads = match window.navigator().get_gamepads() {
        Ok(p) => p,
        Err(_) => return (Default::default(), false),
    };
    for pad in pads.iter() {
        // Empty slots are null. (Not an instanceof check: the getters are
        // all that is read.)
        if !pad.is_object() {
            continue;
        }
        let pad: web_sys::Gamepad = pad.unchecked_into();
        if !pad.connected() {
            continue;
        }
        let axes: Vec<f64> = pad.axes().iter().filter_map(|a| a.as_f64()).collect();
        return (crate::controls::Stick::from_axes(&axes), true);
    }
    (Default::default(), false)
}

/// requestAnimationFrame, forever: resize the canvas to its box, run a
/// frame, publish the status.
fn run(
    window: web_sys::Window,
    canvas: HtmlCanvasElement,
    app: Rc<RefCell<App>>,
    pointer: Rc<RefCell<Pointer>>,
) {
    let slot: Rc<RefCell<Option<Closure<dyn FnMut(f64)>>>> = Rc::new(RefCell::new(None));
    let again = slot.clone();
    let w2 = window.clone();
    *slot.borrow_mut() = Some(Closure::new(move |now: f64| {
        let (cw, ch) = (canvas.client_width().max(1), canvas.client_height().max(1));
        if canvas.width() != cw as u32 || canvas.height() != ch as u32 {
            canvas.set_width(cw as u32);
            canvas.set_height(ch as u32);
        }
        {
            let mut app = app.borrow_mut();
            let (stick, pad) = gamepad(&w2);
            app.status.gamepad = pad;
            let mut p = pointer.borrow_mut();
            p.keys.stick = stick;
            app.frame(now, cw, ch, &mut p);
            app.status.publish();
        }
        if let Some(cb) = again.borrow().as_ref() {
            let _ = w2.request_animation_frame(cb.as_ref().unchecked_ref());
        }
    }));
    let first = slot.borrow();
    if let Some(cb) = first.as_ref() {
        let _ = window.request_animation_frame(cb.as_ref().unchecked_ref());
    }
}
