//! The debug panel's page elements: the view checkboxes (kept in step
//! with the keys), the analysis plot with its clip <select>, and the line
//! saying what became of a dropped model.

use crate::views::{Views, ALL};
use wasm_bindgen::JsCast;
use web_sys::{Document, HtmlInputElement, HtmlSelectElement};

fn document() -> Option<Document> {
    web_sys::window()?.document()
}

/// Ticks the checkboxes (`input[data-view]`) as `views` says.
pub fn sync(views: &Views) {
    let Some(d) = document() else { return };
    for (name, _) in ALL {
        let Some(input) = d
            .query_selector(&format!("input[data-view={name}]"))
            .ok()
            .flatten()
            .and_then(|e| e.dyn_into::<HtmlInputElement>().ok())
        else {
            continue;
        };
        if input.checked() != views.get(name) {
            input.set_checked(views.get(name));
        }
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// What the plot box shows now.
#[derive(Default, PartialEq)]
pub struct Shown {
    /// The model whose clips the <select> lists, and the clip plotted.
    pub model: Option<String>,
    pub clip: Option<String>,
}

/// Shows (or, with `plots` `None`, hides) the plot box: the <select>
/// lists `plots`' clips of `model`, and the clip `wanted` (else the one
/// shown, else the first) is plotted. Touches the page only when
/// something changed. Returns the clip plotted.
pub fn plot(
    shown: &mut Shown,
    model: Option<&str>,
    plots: Option<&[(String, String)]>,
    wanted: Option<&str>,
) -> Option<String> {
    let d = document()?;
    let boxed = d.get_element_by_id("plotbox")?;
    let Some(plots) = plots.filter(|p| !p.is_empty()) else {
        if shown.model.is_some() || boxed.class_name() == "shown" {
            boxed.set_class_name("");
            *shown = Shown::default();
        }
        return None;
    };
    let select: HtmlSelectElement = d.get_element_by_id("clip")?.dyn_into().ok()?;
    if shown.model.as_deref() != model {
        let options: String = plots
            .iter()
            .map(|(name, _)| format!("<option value=\"{0}\">{0}</option>", escape(name)))
            .collect();
        select.set_inner_html(&options);
        shown.model = model.map(str::to_owned);
        shown.clip = None;
    }
    let pick = |n: Option<&str>| n.and_then(|n| plots.iter().find(|p| p.0 == n));
    let (name, svg) = pick(wanted)
        .or_else(|| pick(shown.clip.as_deref()))
        .unwrap_or(&plots[0]);
    if shown.clip.as_deref() != Some(name.as_str()) {
        d.get_element_by_id("plot")?.set_inner_html(svg);
        select.set_value(name);
        shown.clip = Some(name.clone());
    }
    boxed.set_class_name("shown");
    shown.clip.clone()
}

/// The drop line: what became of a dropped model.
pub fn drop_line(text: &str, error: bool) {
    if let Some(el) = document().and_then(|d| d.get_element_by_id("drop")) {
        el.set_text_content(Some(text));
        el.set_class_name(if error { "error" } else { "" });
    }
}
