//! The 2D debug views, drawn on a canvas over the WebGL one: the blend
//! graph (velocity space) and the cycle graph (scrolling strips).

use crate::{
    blendgraph::Graph,
    cycles::{History, SECONDS},
};
use footfall::analysis::ClipKind;
use wasm_bindgen::JsCast;
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement};

/// The blend graph's box, pixels.
const GRAPH: f64 = 220.0;
/// One leg's strip of the cycle graph, pixels.
const STRIP_H: f64 = 22.0;
const STRIP_W: f64 = 320.0;
const MARGIN: f64 = 10.0;

pub struct Overlay {
    canvas: HtmlCanvasElement,
    ctx: CanvasRenderingContext2d,
    blank: bool,
}

impl Overlay {
    /// The page's `#overlay` canvas, if it has one.
    pub fn find() -> Option<Self> {
        let canvas: HtmlCanvasElement = web_sys::window()?
            .document()?
            .get_element_by_id("overlay")?
            .dyn_into()
            .ok()?;
        let ctx = canvas.get_context("2d").ok()??.dyn_into().ok()?;
        Some(Self {
            canvas,
            ctx,
            blank: false,
        })
    }

    /// Sizes the canvas to its box and clears it; false (nothing to do)
    /// when it is already blank and nothing is to be drawn.
    pub fn begin(&mut self, drawing: bool) -> bool {
        if !drawing && self.blank {
            return false;
        }
        let (w, h) = (
            self.canvas.client_width().max(1),
            self.canvas.client_height().max(1),
        );
        if self.canvas.width() != w as u32 || self.canvas.height() != h as u32 {
            self.canvas.set_width(w as u32);
            self.canvas.set_height(h as u32);
        }
        self.ctx.clear_rect(0.0, 0.0, w as f64, h as f64);
        self.blank = !drawing;
        drawing
    }

    fn panel(&self, x: f64, y: f64, w: f64, h: f64, title: &str) {
        let c = &self.ctx;
        c.set_fill_style_str("rgba(20, 30, 40, 0.78)");
        c.fill_rect(x, y, w, h);
        c.set_fill_style_str("#e8eef4");
        c.set_font("12px system-ui, sans-serif");
        let _ = c.fill_text(title, x + 6.0, y + 14.0);
    }

    /// The blend graph in the top right corner (below the network
    /// panel's line); returns the dots drawn
    /// (the motions and the current velocity).
    pub fn blend(&self, g: &Graph, name: &str) -> usize {
        let c = &self.ctx;
        let x0 = self.canvas.width() as f64 - GRAPH - MARGIN;
        let y0 = 64.0;
        self.panel(
            x0,
            y0 - 20.0,
            GRAPH,
            GRAPH + 20.0,
            &format!("blend · {name} · ±{:.1} m/s", g.extent),
        );
        // Axes through zero velocity.
        c.set_stroke_style_str("rgba(232, 238, 244, 0.35)");
        c.begin_path();
        c.move_to(x0, y0 + GRAPH / 2.0);
        c.line_to(x0 + GRAPH, y0 + GRAPH / 2.0);
        c.move_to(x0 + GRAPH / 2.0, y0);
        c.line_to(x0 + GRAPH / 2.0, y0 + GRAPH);
        c.stroke();
        let mut drawn = 0;
        c.set_font("10px system-ui, sans-serif");
        for d in &g.dots {
            let hue = if d.kind == ClipKind::Cycle { 200 } else { 40 };
            let light = 35.0 + 40.0 * d.weight;
            c.set_fill_style_str(&format!("hsl({hue}, 80%, {light:.0}%)"));
            c.begin_path();
            let _ = c.arc(
                x0 + d.at.x as f64,
                y0 + d.at.y as f64,
                d.radius as f64,
                0.0,
                std::f64::consts::TAU,
            );
            c.fill();
            if d.weight > 0.05 {
                c.set_fill_style_str("#ffffff");
                let _ = c.fill_text(
                    &format!("{} {:.0}%", d.name, d.weight * 100.0),
                    x0 + d.at.x as f64 + d.radius as f64 + 2.0,
                    y0 + d.at.y as f64 + 3.0,
                );
            }
            drawn += 1;
        }
        // The blended velocity: a red cross.
        let (cx, cy) = (x0 + g.current.x as f64, y0 + g.current.y as f64);
        c.set_stroke_style_str("#ff4040");
        c.set_line_width(2.0);
        c.begin_path();
        c.move_to(cx - 6.0, cy);
        c.line_to(cx + 6.0, cy);
        c.move_to(cx, cy - 6.0);
        c.line_to(cx, cy + 6.0);
        c.stroke();
        c.set_line_width(1.0);
        drawn + 1
    }

    /// The cycle graph in the bottom right corner: per leg, its stance (dark
    /// bars where planted) and its cycle time (a sawtooth), the newest on
    /// the right. Returns the samples drawn.
    pub fn cycles(&self, h: &History, leg_names: &[String]) -> usize {
        let c = &self.ctx;
        let legs = h.legs();
        let height = legs as f64 * (STRIP_H + 4.0) + 22.0;
        let x0 = self.canvas.width() as f64 - STRIP_W - 70.0 - MARGIN;
        let y0 = (self.canvas.height() as f64 - 64.0 - height).max(GRAPH + 74.0);
        self.panel(
            x0,
            y0,
            STRIP_W + 70.0,
            height,
            &format!("leg cycles · last {SECONDS:.0} s · dark: planted"),
        );
        let newest = (0..legs)
            .filter_map(|l| h.samples(l).last())
            .map(|s| s.time)
            .fold(f64::MIN, f64::max);
        let x_of = |t: f64| x0 + 64.0 + (1.0 - (newest - t) / SECONDS) * STRIP_W;
        let mut drawn = 0;
        c.set_font("10px system-ui, sans-serif");
        for leg in 0..legs {
            let top = y0 + 20.0 + leg as f64 * (STRIP_H + 4.0);
            c.set_fill_style_str("#e8eef4");
            let name = leg_names.get(leg).map_or("leg", |s| s.as_str());
            let _ = c.fill_text(name, x0 + 6.0, top + STRIP_H * 0.65);
            c.set_fill_style_str("rgba(255, 255, 255, 0.12)");
            c.fill_rect(x0 + 64.0, top, STRIP_W, STRIP_H);
            let mut prev: Option<(f64, f32)> = None;
            c.set_stroke_style_str("#7fd1ff");
            c.begin_path();
            for s in h.samples(leg) {
                let x = x_of(s.time);
                if s.planted {
                    c.set_fill_style_str("rgba(10, 15, 20, 0.7)");
                    c.fill_rect(x, top, 2.0, STRIP_H);
                }
                let y = top + STRIP_H - s.cycle as f64 * STRIP_H;
                // The sawtooth drops back at each wrap of the cycle.
                match prev {
                    Some((_, pc)) if s.cycle >= pc - 0.5 => c.line_to(x, y),
                    _ => c.move_to(x, y),
                }
                prev = Some((x, s.cycle));
                drawn += 1;
            }
            c.stroke();
        }
        drawn
    }
}
