//! The view an animator checks the analysis with: per leg, the heel,
//! toe-tip and foot-base height and forward position over the cycle, key
//! times marked and labelled. Plain SVG text, so the CLI writes it to a
//! file and the viewer shows it as is.

use super::{ClipAnalysis, ClipKind};
use crate::{math::cyclic, Rig};
use glam::Vec3;
use std::fmt::Write;

const W: f32 = 900.0;
const PANEL_H: f32 = 150.0;
const MARGIN: f32 = 50.0;

/// One SVG document for one clip.
pub fn svg(a: &ClipAnalysis, rig: &Rig) -> String {
    let rows = a.legs.len().max(1) * 2;
    let h = MARGIN * 1.5 + rows as f32 * (PANEL_H + 20.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{h}" viewBox="0 0 {W} {h}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let title = format!(
        "{} — {:?}, {:.3} s, {:.3} m/s{}",
        a.name,
        a.kind,
        a.duration_s,
        a.native_speed_mps,
        a.reason
            .as_ref()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default()
    );
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="24" font-size="14">{}</text>"#,
        escape(&title)
    );
    let forward = if a.cycle_direction.length() > 0.5 {
        a.cycle_direction
    } else {
        Vec3::Z
    };
    for (i, (leg, c)) in a.legs.iter().zip(&a.curves).enumerate() {
        let name = rig.legs.get(i).map_or("leg", |l| l.name.as_str());
        let y0 = MARGIN + (i * 2) as f32 * (PANEL_H + 20.0);
        let series = |f: &dyn Fn(Vec3) -> f32| -> [Vec<f32>; 3] {
            [
                c.heel.iter().map(|p| f(*p)).collect(),
                c.toe.iter().map(|p| f(*p)).collect(),
                c.base.iter().map(|p| f(*p)).collect(),
            ]
        };
        let keys: Vec<(&str, f32)> = if a.kind == ClipKind::Cycle {
            let abs = |t: f32| cyclic(t + leg.stance_time);
            vec![
                ("stance", leg.stance_time),
                ("lift", abs(leg.lift_time)),
                ("liftoff", abs(leg.liftoff_time)),
                ("postlift", abs(leg.postlift_time)),
                ("preland", abs(leg.preland_time)),
                ("strike", abs(leg.strike_time)),
                ("land", abs(leg.land_time)),
            ]
        } else {
            vec![("stance", leg.stance_time)]
        };
        panel(
            &mut s,
            y0,
            &format!("{name}: height (m)"),
            &series(&|p| p.y),
            &keys,
        );
        panel(
            &mut s,
            y0 + PANEL_H + 20.0,
            &format!("{name}: forward position (m)"),
            &series(&|p| p.dot(forward)),
            &keys,
        );
    }
    s.push_str("</svg>\n");
    s
}

fn panel(s: &mut String, y0: f32, title: &str, series: &[Vec<f32>; 3], keys: &[(&str, f32)]) {
    let (x0, x1) = (MARGIN, W - MARGIN / 2.0);
    let (top, bottom) = (y0 + 14.0, y0 + PANEL_H);
    let (lo, hi) = series
        .iter()
        .flatten()
        .fold((f32::MAX, f32::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    let (lo, hi) = if hi - lo < 1e-6 {
        (lo - 0.01, hi + 0.01)
    } else {
        (lo, hi)
    };
    let sx = |t: f32| x0 + t * (x1 - x0);
    let sy = |v: f32| bottom - (v - lo) / (hi - lo) * (bottom - top);
    let _ = writeln!(
        s,
        r#"<text x="{x0}" y="{}">{}</text>"#,
        y0 + 8.0,
        escape(title)
    );
    let _ = writeln!(
        s,
        r##"<rect x="{x0}" y="{top}" width="{}" height="{}" fill="none" stroke="#999"/>"##,
        x1 - x0,
        bottom - top
    );
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" text-anchor="end" fill="#555">{hi:.3}</text>"##,
        x0 - 4.0,
        top + 8.0
    );
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{bottom}" text-anchor="end" fill="#555">{lo:.3}</text>"##,
        x0 - 4.0
    );
    for (k, (name, t)) in keys.iter().enumerate() {
        let x = sx(*t);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{bottom}" stroke="#c33" stroke-dasharray="3,3"/>"##
        );
        let ly = top + 10.0 + (k % 4) as f32 * 11.0;
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{ly}" fill="#c33">{name}</text>"##,
            x + 2.0
        );
    }
    for (vals, colour) in series.iter().zip(["#1f77b4", "#2ca02c", "#000"]) {
        let n = vals.len().max(1);
        let pts: String = vals
            .iter()
            .enumerate()
            .map(|(i, v)| format!("{:.1},{:.1} ", sx(i as f32 / n as f32), sy(*v)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{colour}" stroke-width="1.3" points="{pts}"/>"#
        );
    }
    let mut lx = x1 - 170.0;
    for (colour, label) in [
        ("#1f77b4", "heel"),
        ("#2ca02c", "toe tip"),
        ("#000", "base"),
    ] {
        let _ = writeln!(
            s,
            r#"<text x="{lx}" y="{}" fill="{colour}">{label}</text>"#,
            y0 + 8.0
        );
        lx += 55.0;
    }
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
