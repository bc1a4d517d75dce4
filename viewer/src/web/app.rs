//! The viewer's state and its per-frame work: take the input, advance the
//! world (the stream's news, or the offline world's ticks), pose every
//! character, draw, and publish the status.

use super::{
    gpu::{Gpu, GpuModel},
    net::{fetch, post_bytes, Inbox, NetEvent, Socket},
    overlay::Overlay,
    panel,
    status::{Status, Upload},
};
use crate::{
    assets::Asset,
    blendgraph,
    camera::{pick, Orbit},
    controls::Keys,
    cycles::History,
    flight, ground,
    interp::{Clock, Tracks, DELAY_TICKS},
    markers,
    netstats::NetStats,
    offline::{Offline, PLAYER_START},
    own::Own,
    scene::{slots_needed, DrawList, Poser},
    stream::{Control, StreamClient},
    upload::{self, Decision},
    views::Views,
};
use footfall::{
    solver::Locomotion,
    terrain::Ground,
    wire::{CharacterFrame, ModelInfo},
    world::{TerrainSpec, UpField},
};
use glam::Vec3;
use std::{collections::HashMap, rc::Rc, sync::Arc};

/// Milliseconds before reconnecting after an error or a closed socket.
const RECONNECT_MS: f64 = 1000.0;

/// How often the round trip is measured, ms.
const PROBE_MS: f64 = 2000.0;

/// The model the visitor walks.
const OWN_MODEL: &str = "biped";

/// Pointer input gathered between frames.
#[derive(Default)]
pub struct Pointer {
    pub keys: Keys,
    pub drag: (f32, f32),
    pub wheel: f32,
    /// A click (press and release without dragging) at canvas pixels.
    pub click: Option<(f32, f32)>,
    /// The debug views and panels on (keys or the panel's checkboxes).
    pub views: Views,
    /// The clip chosen in the panel's <select> for the analysis plot.
    pub clip: Option<String>,
    /// Files dropped on the page since the last frame.
    pub dropped: Vec<Dropped>,
}

/// A file dropped on the page.
pub struct Dropped {
    /// Its name (`None`: the drop carried no file).
    pub name: Option<String>,
    pub size: usize,
    pub bytes: Result<Vec<u8>, String>,
}

/// The streamed world.
struct Online {
    url: String,
    inbox: Inbox,
    generation: u32,
    socket: Option<Socket>,
    client: StreamClient,
    tracks: Tracks,
    clock: Clock,
    /// The visitor's character, predicted here.
    own: Option<Own>,
    /// Its model's key in the stream (from its track).
    own_key: Option<u32>,
    spawn_requested: bool,
    reconnect_at: Option<f64>,
    /// Analysed models by name, kept across reconnects.
    cache: HashMap<String, Arc<Locomotion>>,
    terrain: Option<TerrainSpec>,
    /// The terrain's ground, for the prediction's raycasts.
    ground: Option<(Box<dyn Ground>, UpField)>,
    net: NetStats,
    /// When the next round-trip probe goes out, ms.
    probe_at: f64,
    /// A dropped model analysed here (model id, analysis) for the plot
    /// panel, and its character to follow once spawned.
    dropped_model: Option<(String, Arc<Locomotion>)>,
    follow_request: Option<u32>,
}

enum Mode {
    Offline(Box<Offline>),
    Online(Box<Online>),
}

pub struct App {
    gpu: Gpu,
    mode: Mode,
    camera: Orbit,
    follow: Option<u32>,
    list: DrawList,
    states: Vec<(u32, u32, CharacterFrame)>,
    posers: HashMap<u32, Poser>,
    models: HashMap<u32, Rc<GpuModel>>,
    last_ms: Option<f64>,
    views: Views,
    /// The followed character's leg cycles (the cycle graph).
    history: History,
    flight_scratch: Vec<Vec3>,
    overlay: Option<Overlay>,
    /// Analysis plots per model name, made when first shown.
    plots: HashMap<String, Rc<Vec<(String, String)>>>,
    plot_shown: panel::Shown,
    /// The plot panel shows the dropped model (until another character
    /// is followed), else the followed character's.
    plot_dropped: Option<(String, Arc<Locomotion>)>,
    /// The bone row the terrain is drawn with (the identity).
    terrain_row: u32,
    marker_scratch: Vec<(markers::Kind, glam::Mat4)>,
    pub status: Status,
}

/// The stream's address beside the page (so any host or port serves it).
fn stream_url() -> String {
    let loc = web_sys::window().map(|w| w.location());
    let host = loc
        .as_ref()
        .and_then(|l| l.host().ok())
        .unwrap_or_else(|| "127.0.0.1:8080".into());
    let secure = loc.and_then(|l| l.protocol().ok()).as_deref() == Some("https:");
    format!(
        "{}://{host}/api/v1/worlds/1/stream",
        if secure { "wss" } else { "ws" }
    )
}

impl App {
    pub fn new(gpu: Gpu, offline: bool, inbox: Inbox) -> Result<Self, String> {
        let mut status = Status {
            webgl2: true,
            mode: if offline { "offline" } else { "online" },
            ..Default::default()
        };
        let mut app_models = HashMap::new();
        let mut gpu = gpu;
        let mode = if offline {
            let o = Offline::new().map_err(|e| format!("the offline world: {e}"))?;
            gpu.set_terrain(&ground::mesh(o.world.terrain()).map_err(|e| e.to_string())?)?;
            for (key, a) in o.assets.iter().enumerate() {
                app_models.insert(key as u32, gpu.model(&a.name, a.model())?);
            }
            status.own_character = Some(o.player);
            status.connected = true;
            Mode::Offline(Box::new(o))
        } else {
            Mode::Online(Box::new(Online {
                url: stream_url(),
                inbox,
                generation: 0,
                socket: None,
                client: StreamClient::new(),
                tracks: Tracks::default(),
                clock: Clock::default(),
                own: None,
                own_key: None,
                spawn_requested: false,
                reconnect_at: Some(0.0),
                cache: HashMap::new(),
                terrain: None,
                ground: None,
                net: NetStats::default(),
                probe_at: 0.0,
                dropped_model: None,
                follow_request: None,
            }))
        };
        let follow = status.own_character;
        Ok(Self {
            gpu,
            mode,
            camera: Orbit::default(),
            follow,
            list: DrawList::default(),
            states: Vec::new(),
            posers: HashMap::new(),
            models: app_models,
            last_ms: None,
            views: Views::default(),
            history: History::default(),
            flight_scratch: Vec::new(),
            overlay: Overlay::find(),
            plots: HashMap::new(),
            plot_shown: panel::Shown::default(),
            plot_dropped: None,
            terrain_row: 0,
            marker_scratch: Vec::new(),
            status,
        })
    }

    /// One animation frame at `now` (ms) into a `w` × `h` canvas.
    pub fn frame(&mut self, now: f64, w: i32, h: i32, pointer: &mut Pointer) {
        let perf = web_sys::window().and_then(|w| w.performance());
        let t0 = perf.as_ref().map_or(0.0, |p| p.now());
        let dt = self.last_ms.map_or(0.0, |l| (now - l).clamp(0.0, 250.0)) / 1000.0;
        self.last_ms = Some(now);
        self.camera.drag(pointer.drag.0, pointer.drag.1);
        self.camera.zoom(pointer.wheel);
        pointer.drag = (0.0, 0.0);
        pointer.wheel = 0.0;
        let keys = pointer.keys;
        self.views = pointer.views;
        self.status.views = pointer.views;
        panel::sync(&self.views);
        for d in pointer.dropped.drain(..) {
            self.dropped(d);
        }
        match &mut self.mode {
            Mode::Offline(o) => {
                let input = keys.input(o.player_orientation(), o.player_speed);
                let _ = o.set_input(input);
                o.advance(dt);
                o.states(&mut self.states);
                self.status.own_position = o.player_position();
                self.status.tick = o.world.tick();
            }
            Mode::Online(on) => {
                online_frame(
                    on,
                    now,
                    dt,
                    keys,
                    &mut self.gpu,
                    &mut self.models,
                    &mut self.posers,
                    &mut self.status,
                );
                if let Some((id, loco)) = on.dropped_model.take() {
                    self.plots.remove(&id);
                    self.plot_dropped = Some((id, loco));
                }
                if let Some(id) = on.follow_request.take() {
                    self.follow = Some(id);
                }
                let own_id = on.own.as_ref().filter(|o| o.predicting()).map(|o| o.id);
                // Sampled into the buffers of the last frame's states, so a
                // steady crowd allocates nothing here.
                let mut n = 0;
                if let Some(t) = on.clock.now() {
                    self.states
                        .resize_with(on.tracks.tracks.len(), Default::default);
                    for (&id, track) in &on.tracks.tracks {
                        if Some(id) == own_id {
                            continue;
                        }
                        let s = &mut self.states[n];
                        if track.sample(t, &mut s.2) {
                            (s.0, s.1) = (id, track.model);
                            n += 1;
                        }
                    }
                }
                self.states.truncate(n);
                // The visitor's own character: the prediction, not the
                // delayed stream.
                if let (Some(own), Some(key)) = (&on.own, on.own_key) {
                    let mut s = (own.id, key, CharacterFrame::default());
                    if own.state_into(&mut s.2) {
                        self.states.push(s);
                    }
                }
            }
        }
        self.status.characters = self.states.len();
        // The camera follows the chosen character, else the visitor's own.
        let follow = self.follow.or(self.status.own_character);
        if let Some(s) = self.states.iter().find(|s| Some(s.0) == follow) {
            let goal = s.2.root_position + Vec3::Y * 0.8;
            let k = 1.0 - (-dt as f32 * 6.0).exp();
            self.camera.target = if self.camera.target == Vec3::ZERO {
                goal
            } else {
                self.camera.target.lerp(goal, k)
            };
        }
        self.pose();
        let t1 = perf.as_ref().map_or(0.0, |p| p.now());
        let drawn = self.submit(w, h);
        let upload_ms = drawn.upload_ms;
        self.status.textured_meshes = drawn.textured;
        self.status.textures_by_browser = self.gpu.textures_loaded.by_browser.get();
        self.status.textures_in_page = self.gpu.textures_loaded.in_page.get();
        if let Some((x, y)) = pointer.click.take() {
            let (o, d) = self.camera.ray(x, y, w as f32, h as f32);
            if let Some(id) = pick(o, d, &self.list.pickables) {
                self.follow = Some(id);
                self.plot_dropped = None;
            }
        }
        self.status.following = self.follow.or(self.status.own_character);
        self.debug_views(now, pointer.clip.as_deref());
        self.status.frames_drawn += 1;
        if let Some(p) = perf {
            let t2 = p.now();
            smooth(&mut self.status.work_ms, t2 - t0);
            smooth(&mut self.status.update_ms, t1 - t0);
            smooth(&mut self.status.draw_ms, t2 - t1);
            smooth(&mut self.status.upload_ms, upload_ms);
            let t = &mut self.status.totals;
            t.work_ms += t2 - t0;
            t.update_ms += t1 - t0;
            t.draw_ms += t2 - t1;
            t.upload_ms += upload_ms;
        }
    }

    /// Poses every character into the draw list (the bone rows).
    fn pose(&mut self) {
        let width = self.asset_slots();
        self.list.begin(width);
        self.status.drawn.flight_markers = 0;
        self.status.drawn.flight_legs = 0;
        self.terrain_row = self.list.identity_row();
        for (id, key, state) in &self.states {
            let asset = match &self.mode {
                Mode::Offline(o) => o.assets.get(*key as usize),
                Mode::Online(on) => on.client.asset(*key),
            };
            let Some(asset) = asset else { continue };
            if !self.list.posed(&mut self.posers, *id, *key, asset, state) {
                continue;
            }
            if self.views.flight {
                let size = 0.03 * asset.loco.leg_length;
                self.flight_scratch.clear();
                self.status.drawn.flight_legs +=
                    flight::paths(&asset.loco, state, &mut self.flight_scratch);
                for &p in &self.flight_scratch {
                    self.list
                        .marker(markers::Kind::Flight, markers::dot(p, size));
                }
                // Where the pose has each foot in flight now.
                for (leg, l) in asset.loco.rig.legs.iter().zip(&state.legs) {
                    if l.phase != footfall::solver::LegPhase::Flight {
                        continue;
                    }
                    let Some(poser) = self.posers.get(key) else {
                        continue;
                    };
                    if let Some(p) = poser.joint(leg.ankle as usize) {
                        let at = state.root_position + state.root_orientation * p;
                        self.list
                            .marker(markers::Kind::Foot, markers::dot(at, 2.0 * size));
                        self.status.drawn.flight_markers += 1;
                    }
                }
                self.status.drawn.flight_markers += self.flight_scratch.len();
            }
            if self.views.footprints {
                self.marker_scratch.clear();
                markers::of(state, &mut self.marker_scratch);
                for &(kind, m) in &self.marker_scratch {
                    self.list.marker(kind, m);
                }
            }
        }
    }

    /// Hands the frame to WebGL.
    fn submit(&mut self, w: i32, h: i32) -> super::gpu::Drawn {
        let vp = self.camera.projection(w as f32 / h.max(1) as f32) * self.camera.view();
        self.gpu.draw(
            w,
            h,
            vp,
            self.camera.eye(),
            &self.list,
            Some(self.terrain_row),
            &self.models,
        )
    }

    /// The 2D views (blend graph, cycle graph) of the followed character
    /// and the analysis plot panel.
    fn debug_views(&mut self, now: f64, wanted_clip: Option<&str>) {
        let followed = self
            .status
            .following
            .and_then(|f| self.states.iter().find(|s| s.0 == f));
        let asset = followed.and_then(|s| match &self.mode {
            Mode::Offline(o) => o.assets.get(s.1 as usize),
            Mode::Online(on) => on.client.asset(s.1),
        });
        let d = &mut self.status.drawn;
        (d.blend_dots, d.cycle_samples) = (0, 0);
        match (followed, self.views.cycles) {
            (Some((id, _, state)), true) => self.history.push(*id, now / 1000.0, &state.legs),
            _ => self.history.clear(),
        }
        let drawing = followed.is_some() && (self.views.blend || self.views.cycles);
        if let Some(o) = self
            .overlay
            .as_mut()
            .and_then(|o| o.begin(drawing).then_some(o))
        {
            if let (Some((_, _, state)), Some(a)) = (followed, asset) {
                if self.views.blend {
                    let g =
                        blendgraph::layout(&blendgraph::motions(&a.loco), &state.weights, 220.0);
                    self.status.drawn.blend_dots = o.blend(&g, &a.name);
                }
                if self.views.cycles {
                    let names: Vec<String> =
                        a.loco.rig.legs.iter().map(|l| l.name.clone()).collect();
                    self.status.drawn.cycle_samples = o.cycles(&self.history, &names);
                }
            }
        }
        // The plot: the dropped model's, else the followed character's.
        let source = match (&self.plot_dropped, asset) {
            (Some((name, loco)), _) => Some((name.clone(), loco.clone())),
            (None, Some(a)) => Some((a.name.clone(), a.loco.clone())),
            (None, None) => None,
        };
        let plots = match (&source, self.views.plot) {
            (Some((name, loco)), true) => Some(
                self.plots
                    .entry(name.clone())
                    .or_insert_with(|| Rc::new(upload::plots(loco)))
                    .clone(),
            ),
            _ => None,
        };
        let model = source.as_ref().map(|s| s.0.as_str());
        self.status.plot_clip = panel::plot(
            &mut self.plot_shown,
            model,
            plots.as_deref().map(|p| &p[..]),
            wanted_clip,
        );
        self.status.drawn.plot_clips = plots.map_or(0, |p| p.len());
        self.status.plot_model = self.plot_shown.model.clone();
    }

    /// A file dropped on the page: refused in words, or uploaded.
    fn dropped(&mut self, d: Dropped) {
        let online = matches!(self.mode, Mode::Online(_));
        let file = d.name.clone().unwrap_or_default();
        let decision = upload::decide(online, d.name.as_deref().map(|n| (n, d.size)));
        let (bytes, name, on) = match (decision, d.bytes, &self.mode) {
            (Decision::Refuse(why), _, _) => return self.upload_failed(&file, why),
            (_, Err(e), _) => {
                return self.upload_failed(&file, upload::failure(&file, "reading", &e))
            }
            (Decision::Upload { name }, Ok(bytes), Mode::Online(on)) => (bytes, name, on),
            (Decision::Upload { .. }, Ok(_), Mode::Offline(_)) => return,
        };
        let message = format!("uploading '{file}'…");
        panel::drop_line(&message, false);
        self.status.upload = Some(Upload {
            file: file.clone(),
            stage: "uploading",
            message,
            ..Default::default()
        });
        let (inbox, generation) = (on.inbox.clone(), on.generation);
        wasm_bindgen_futures::spawn_local(async move {
            let url = format!("api/v1/models?name={}", js_sys::encode_uri_component(&name));
            let r = post_bytes(&url, "model/gltf-binary", &bytes).await;
            inbox
                .borrow_mut()
                .push_back((generation, NetEvent::Uploaded(file, bytes, r)));
        });
    }

    fn upload_failed(&mut self, file: &str, message: String) {
        panel::drop_line(&message, true);
        self.status.upload = Some(Upload {
            file: file.to_owned(),
            stage: "error",
            message,
            ..Default::default()
        });
    }

    fn asset_slots(&self) -> usize {
        match &self.mode {
            Mode::Offline(o) => o.assets.iter().map(|a| slots_needed(a.model())).max(),
            Mode::Online(on) => on
                .client
                .assets()
                .map(|(_, a)| slots_needed(a.model()))
                .max(),
        }
        .unwrap_or(1)
    }
}

/// The stream's part of a frame: handle what arrived, reconnect when due,
/// advance the render clock, send the visitor's input.
#[allow(clippy::too_many_arguments)]
fn online_frame(
    on: &mut Online,
    now: f64,
    dt: f64,
    keys: Keys,
    gpu: &mut Gpu,
    models: &mut HashMap<u32, Rc<GpuModel>>,
    posers: &mut HashMap<u32, Poser>,
    status: &mut Status,
) {
    if on.reconnect_at.is_some_and(|t| now >= t) {
        on.reconnect_at = None;
        on.generation += 1;
        on.client = StreamClient::new();
        on.tracks.clear();
        on.clock = Clock::default();
        models.clear();
        posers.clear();
        match Socket::open(&on.url, on.generation, &on.inbox) {
            Ok(s) => on.socket = Some(s),
            Err(e) => fail(on, status, now, e),
        }
    }
    let events: Vec<_> = on.inbox.borrow_mut().drain(..).collect();
    // Only the newest frame of the batch is decoded: the server codes each
    // frame against the tick we acknowledged, not against the previous
    // frame, so the older ones can be dropped, and a slow page (a hidden
    // tab, a software renderer) does not fall further behind decoding
    // frames it would never draw.
    let newest_binary = events
        .iter()
        .rposition(|(g, e)| *g == on.generation && matches!(e, NetEvent::Binary(_)));
    for (i, (generation, event)) in events.into_iter().enumerate() {
        if matches!(event, NetEvent::Binary(_)) && Some(i) != newest_binary {
            status.frames_skipped += 1;
            continue;
        }
        // Spawns and model downloads outlive a reconnect; socket events
        // of an old connection do not.
        let current = generation == on.generation;
        match event {
            NetEvent::Open if current => status.connected = true,
            NetEvent::Text(text) if current => match on.client.text(&text) {
                Ok(Control::Welcome(w, list)) => {
                    if on.terrain.as_ref() != Some(&w.terrain) {
                        match ground::mesh(&w.terrain) {
                            Ok(m) => {
                                if let Err(e) = gpu.set_terrain(&m) {
                                    status.error = Some(e);
                                }
                            }
                            Err(e) => status.error = Some(format!("the terrain: {e}")),
                        }
                        on.ground = w.terrain.build().ok();
                        on.terrain = Some(w.terrain.clone());
                    }
                    load_models(on, gpu, models, status, now, list);
                    // A new socket: claim our character again, so its
                    // mover is echoed here.
                    if let (Some(own), Some(s)) = (&on.own, &on.socket) {
                        s.send(&own.claim().to_json());
                    }
                    if !on.spawn_requested {
                        on.spawn_requested = true;
                        request_spawn(&on.inbox, on.generation, w.world);
                    }
                }
                Ok(Control::Models(list)) => load_models(on, gpu, models, status, now, list),
                Ok(Control::Refused { code, message }) => {
                    status.error = Some(format!("the server refused a message: {code}: {message}"))
                }
                Ok(Control::Moved(e)) => {
                    let hz = on.client.welcome().map_or(60.0, |w| w.tick_hz);
                    if let (Some(own), Some((g, up))) = (&mut on.own, &on.ground) {
                        own.echo(&e, g.as_ref(), *up, 1.0 / hz);
                    }
                }
                Err(e) => fail(on, status, now, format!("a bad control message: {e}")),
            },
            NetEvent::Binary(bytes) if current => {
                status.totals.frames_decoded += 1;
                match timed(&mut status.decode_ms, &mut status.totals.decode_ms, || {
                    on.client.frame(&bytes, &mut on.tracks.spare)
                }) {
                    Ok(Ok(update)) => {
                        on.net.frame(now, bytes.len());
                        for (id, model, state) in update.characters {
                            on.tracks.push(update.tick, id, model, state);
                        }
                        for id in update.removed {
                            on.tracks.remove(id);
                        }
                        if let Some(s) = &on.socket {
                            s.send(&update.ack);
                        }
                        status.frames_received += 1;
                        status.tick = update.tick;
                        if status
                            .error
                            .as_deref()
                            .is_some_and(|e| e.starts_with("reconnecting"))
                        {
                            status.error = None;
                        }
                    }
                    Ok(Err(_skipped)) => status.frames_skipped += 1,
                    Err(e) => fail(on, status, now, format!("a bad frame from the server: {e}")),
                }
            }
            NetEvent::Closed(reason) if current => fail(on, status, now, reason),
            NetEvent::Spawned(Ok((id, token))) => {
                let loco = on.cache.get(OWN_MODEL).cloned().map(Ok).unwrap_or_else(|| {
                    Asset::builtin(OWN_MODEL)
                        .map(|a| a.loco)
                        .map_err(|e| e.to_string())
                });
                match loco {
                    Ok(loco) => {
                        let own = Own::new(id, token, loco);
                        if let Some(s) = &on.socket {
                            s.send(&own.claim().to_json());
                        }
                        on.own = Some(own);
                        status.own_character = Some(id);
                    }
                    Err(e) => status.error = Some(format!("your character's model: {e}")),
                }
            }
            NetEvent::Spawned(Err(e)) => {
                status.error = Some(format!("spawning your character: {e}"))
            }
            NetEvent::RoundTrip(ms) => on.net.rtt_ms = Some(ms),
            NetEvent::Uploaded(file, bytes, r) => uploaded(on, status, file, &bytes, r),
            NetEvent::SpawnedDrop(file, r) => {
                let id = r.and_then(|(code, body)| upload::spawned_id(code, &body));
                let Some(u) = status.upload.as_mut().filter(|u| u.file == file) else {
                    continue;
                };
                match id {
                    Ok(id) => {
                        u.stage = "done";
                        u.character = Some(id);
                        u.message = format!("'{file}' added: character {id} walks in the world");
                        on.follow_request = Some(id);
                    }
                    Err(e) => {
                        u.stage = "error";
                        u.message = upload::failure(&file, "spawning", &e);
                    }
                }
                panel::drop_line(&u.message, u.stage == "error");
            }
            NetEvent::Glb(model, name, bytes) => {
                let asset =
                    bytes.and_then(|b| Asset::from_glb(&name, &b).map_err(|e| e.to_string()));
                match asset {
                    Ok(a) => {
                        on.cache.insert(name, a.loco.clone());
                        if current {
                            add_asset(on, gpu, models, status, now, model, a);
                        }
                    }
                    Err(e) => status.error = Some(format!("model '{name}': {e}")),
                }
            }
            _ => {}
        }
    }
    if let Some(newest) = on.tracks.newest_tick {
        let hz = on.client.welcome().map_or(60.0, |w| w.tick_hz as f64);
        let t = on.clock.advance(dt, hz, newest);
        on.net.delay_ms = Some((newest as f64 - t) / hz * 1000.0);
    }
    if now >= on.probe_at && status.connected {
        on.probe_at = now + PROBE_MS;
        probe_round_trip(&on.inbox, on.generation);
    }
    let (fps, bps) = on.net.rates(now);
    status.net = Some(super::status::Net {
        frames_per_second: fps,
        bytes_per_second: bps,
        rtt_ms: on.net.rtt_ms,
        delay_ms: on.net.delay_ms.unwrap_or(DELAY_TICKS / 60.0 * 1000.0),
    });
    // The visitor's character: the keys become moves, predicted here and
    // sent to the server.
    let Some(own) = &mut on.own else { return };
    if on.own_key.is_none() {
        on.own_key = on.tracks.tracks.get(&own.id).map(|t| t.model);
    }
    let Some((ground, up)) = &on.ground else {
        return;
    };
    let hz = on.client.welcome().map_or(60.0, |w| w.tick_hz);
    let out = own.frame(
        status.frames_drawn,
        dt,
        keys,
        ground.as_ref(),
        *up,
        1.0 / hz,
    );
    if let Some(s) = &on.socket {
        for m in &out {
            s.send(&m.to_json());
        }
    }
    status.own_position = own.position();
    status.prediction = own.predicting().then_some(own.stats);
}

/// A dropped model's upload answered: analyse it here (for the plot
/// panel and to draw it), and spawn a wanderer of it; or say why not.
fn uploaded(
    on: &mut Online,
    status: &mut Status,
    file: String,
    bytes: &[u8],
    answer: Result<(u16, Vec<u8>), String>,
) {
    let id = answer.and_then(|(code, body)| upload::uploaded_id(code, &body));
    let result = id.and_then(|id| {
        let asset =
            Asset::from_glb(&id, bytes).map_err(|e| format!("it did not analyse here: {e}"))?;
        Ok((id, asset))
    });
    let u = status.upload.get_or_insert_with(Default::default);
    u.file = file.clone();
    match result {
        Ok((id, asset)) => {
            on.cache.insert(id.clone(), asset.loco.clone());
            on.dropped_model = Some((id.clone(), asset.loco));
            u.stage = "spawning";
            u.model = Some(id.clone());
            u.message = format!("'{file}' uploaded; adding it to the world…");
            let near = status.own_position.unwrap_or(PLAYER_START);
            let world = on.client.welcome().map_or(1, |w| w.world);
            let (inbox, generation) = (on.inbox.clone(), on.generation);
            wasm_bindgen_futures::spawn_local(async move {
                let body = upload::spawn_body(&id, near);
                let r = fetch(&format!("api/v1/worlds/{world}/characters"), Some(&body)).await;
                inbox
                    .borrow_mut()
                    .push_back((generation, NetEvent::SpawnedDrop(file, r)));
            });
            panel::drop_line(&u.message, false);
        }
        Err(e) => {
            u.stage = "error";
            u.message = upload::failure(&file, "uploading", &e);
            panel::drop_line(&u.message, true);
        }
    }
}

/// Shows `why`, drops the connection and reconnects shortly.
fn fail(on: &mut Online, status: &mut Status, now: f64, why: String) {
    status.error = Some(format!("reconnecting: {why}"));
    status.connected = false;
    status.reconnects += 1;
    on.socket = None;
    on.generation += 1;
    on.reconnect_at = Some(now + RECONNECT_MS);
}

fn load_models(
    on: &mut Online,
    gpu: &mut Gpu,
    models: &mut HashMap<u32, Rc<GpuModel>>,
    status: &mut Status,
    now: f64,
    list: Vec<ModelInfo>,
) {
    for info in list {
        if let Some(loco) = on.cache.get(&info.name) {
            match Asset::new(&info.name, loco.clone()) {
                Ok(a) => add_asset(on, gpu, models, status, now, info.model, a),
                Err(e) => status.error = Some(e.to_string()),
            }
        } else if footfall::demo::NAMES.contains(&info.name.as_str()) {
            match Asset::builtin(&info.name) {
                Ok(a) => {
                    on.cache.insert(info.name.clone(), a.loco.clone());
                    add_asset(on, gpu, models, status, now, info.model, a);
                }
                Err(e) => status.error = Some(format!("built-in '{}': {e}", info.name)),
            }
        } else {
            // An upload: the server's own file, analysed here as there.
            let inbox = on.inbox.clone();
            let generation = on.generation;
            wasm_bindgen_futures::spawn_local(async move {
                let url = format!("api/v1/models/{}/glb", info.name);
                let r = match fetch(&url, None).await {
                    Ok((200, bytes)) => Ok(bytes),
                    Ok((code, _)) => Err(format!("GET {url}: HTTP {code}")),
                    Err(e) => Err(e),
                };
                inbox
                    .borrow_mut()
                    .push_back((generation, NetEvent::Glb(info.model, info.name, r)));
            });
        }
    }
}

fn add_asset(
    on: &mut Online,
    gpu: &mut Gpu,
    models: &mut HashMap<u32, Rc<GpuModel>>,
    status: &mut Status,
    now: f64,
    key: u32,
    asset: Asset,
) {
    let gpu_model = gpu.model(&asset.name, asset.model());
    match gpu_model {
        Ok(m) => {
            models.insert(key, m);
        }
        Err(e) => status.error = Some(e),
    }
    if let Err(e) = on.client.add_asset(key, asset) {
        fail(on, status, now, e.to_string());
    }
}

/// `POST /api/v1/worlds/{world}/characters` for the visitor's biped.
fn request_spawn(inbox: &Inbox, generation: u32, world: u32) {
    let inbox = inbox.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let body = serde_json::json!({
            "model": "biped",
            "position": [PLAYER_START.x, 0.0, PLAYER_START.z],
            "controller": "player",
        })
        .to_string();
        let url = format!("api/v1/worlds/{world}/characters");
        let r = match fetch(&url, Some(&body)).await {
            Ok((201, bytes)) => serde_json::from_slice::<serde_json::Value>(&bytes)
                .ok()
                .and_then(|v| {
                    Some((
                        v["id"].as_u64()? as u32,
                        v["control_token"].as_str()?.to_owned(),
                    ))
                })
                .ok_or_else(|| "an unexpected answer".to_owned()),
            Ok((code, bytes)) => Err(format!("HTTP {code}: {}", String::from_utf8_lossy(&bytes))),
            Err(e) => Err(e),
        };
        inbox
            .borrow_mut()
            .push_back((generation, NetEvent::Spawned(r)));
    });
}

/// Times a `GET /healthz` (the stream has no ping of its own): the round
/// trip to the server through the same host and port.
fn probe_round_trip(inbox: &Inbox, generation: u32) {
    let inbox = inbox.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let Some(perf) = web_sys::window().and_then(|w| w.performance()) else {
            return;
        };
        let t0 = perf.now();
        if let Ok((200, _)) = fetch("healthz", None).await {
            inbox
                .borrow_mut()
                .push_back((generation, NetEvent::RoundTrip(perf.now() - t0)));
        }
    });
}

/// Runs `f`, folding its time (ms) into the smoothed figure `into` and
/// the running `total`.
fn timed<T>(into: &mut f64, total: &mut f64, f: impl FnOnce() -> T) -> T {
    let perf = web_sys::window().and_then(|w| w.performance());
    let t0 = perf.as_ref().map_or(0.0, |p| p.now());
    let r = f();
    if let Some(p) = perf {
        let ms = p.now() - t0;
        smooth(into, ms);
        *total += ms;
    }
    r
}

/// An exponential average of a timing, ms (the first sample taken as is).
fn smooth(into: &mut f64, ms: f64) {
    *into = if *into == 0.0 {
        ms
    } else {
        0.9 * *into + 0.1 * ms
    };
}
