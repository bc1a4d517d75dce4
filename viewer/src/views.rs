//! Which debug views are on, toggled from the panel's checkboxes or
//! their keys.

/// The debug views and panels a visitor can switch on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Views {
    /// Footprint slabs (F).
    pub footprints: bool,
    /// The network panel (N).
    pub net: bool,
    /// Feet in flight: their paths from footprint to footprint (P).
    pub flight: bool,
    /// The followed character's blend graph in velocity space (B).
    pub blend: bool,
    /// The followed character's legs' cycles over the last seconds (C).
    pub cycles: bool,
    /// The analysis plot of one of the followed model's clips (I).
    pub plot: bool,
}

/// Every view: its name (the panel checkbox's `data-view`, the status
/// field) and its key (KeyboardEvent.code).
pub const ALL: [(&str, &str); 6] = [
    ("footprints", "KeyF"),
    ("net", "KeyN"),
    ("flight", "KeyP"),
    ("blend", "KeyB"),
    ("cycles", "KeyC"),
    ("plot", "KeyI"),
];

impl Views {
    fn slot(&mut self, name: &str) -> Option<&mut bool> {
        Some(match name {
            "footprints" => &mut self.footprints,
            "net" => &mut self.net,
            "flight" => &mut self.flight,
            "blend" => &mut self.blend,
            "cycles" => &mut self.cycles,
            "plot" => &mut self.plot,
            _ => return None,
        })
    }

    /// Whether view `name` is on (false for names that are no view).
    pub fn get(&self, name: &str) -> bool {
        self.clone().slot(name).is_some_and(|v| *v)
    }

    /// Sets view `name`; false for names that are no view.
    pub fn set(&mut self, name: &str, on: bool) -> bool {
        self.slot(name).map(|v| *v = on).is_some()
    }

    /// Toggles the view whose key `code` is; false for other keys.
    pub fn key(&mut self, code: &str) -> bool {
        match ALL.iter().find(|(_, k)| *k == code) {
            Some((name, _)) => {
                let on = !self.get(name);
                self.set(name, on)
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_key_toggles_its_view_and_only_it() {
        for (name, key) in ALL {
            let mut v = Views::default();
            assert!(v.key(key));
            assert!(v.get(name), "{key} turns {name} on");
            let on: Vec<_> = ALL.iter().filter(|(n, _)| v.get(n)).collect();
            assert_eq!(on.len(), 1, "{key} turned on {on:?}");
            assert!(v.key(key));
            assert_eq!(v, Views::default());
        }
        let mut v = Views::default();
        assert!(!v.key("KeyW"), "W steers, it is no view");
        assert!(!v.set("nothing", true));
        assert!(v.set("plot", true) && v.plot);
    }
}
