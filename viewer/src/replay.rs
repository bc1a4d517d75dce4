//! The viewer's per-frame work for a streamed crowd, on a recorded
//! stream, with no socket, page or GPU in the way: what the crowd
//! benchmark times (natively, and in wasm in the page through the
//! `bench_crowd` export).
//!
//! [`record`] makes the stream as the server makes it — a world of the
//! built-in characters wandering on the demo ground, each tick's states
//! quantised and coded against the previous tick (a client that
//! acknowledges every frame) — and [`Replay`] takes it frame by frame
//! through the same steps as the page's online frame: decode against the
//! baselines, push into the interpolation tracks, advance the render clock
//! one 60 Hz frame, sample every track, step the prediction of our own
//! character, and pose everything into the bone rows the GPU gets.

use crate::{
    assets::Asset,
    interp::{Clock, Tracks},
    scene::{slots_needed, DrawList, Poser},
    stream::{Control, StreamClient},
};
use footfall::{
    terrain::Ground,
    wire::{
        self, CharacterFrame, FrameWriter, Header, Layout, ModelInfo, Quantized, ServerMessage,
    },
    world::{
        demo, Controller, Mover, PlayerInput, Prediction, Steering, TerrainSpec, UpField, Wander,
        World,
    },
    Error,
};
use glam::{Quat, Vec3};
use std::collections::HashMap;
use std::sync::Arc;

/// A recorded stream: the welcome and one binary frame per tick.
pub struct Recording {
    pub welcome: String,
    pub frames: Vec<Vec<u8>>,
}

/// `characters` wanderers (biped, quadruped, hexapod in turn) on the demo
/// ground, `ticks` ticks at 60 Hz, coded as the server codes them for a
/// client that acknowledges every frame (the first a keyframe, then
/// deltas against the previous tick).
pub fn record(characters: usize, ticks: usize, seed: u64) -> Result<Recording, Error> {
    let terrain = TerrainSpec::Demo { seed };
    let mut world = World::new(terrain.clone())?;
    let names = ["biped", "quadruped", "hexapod"];
    let mut layouts = Vec::new();
    let mut models = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let loco = Arc::new(demo::builtin(name)?);
        layouts.push(Layout::new(&loco)?);
        models.push(ModelInfo {
            model: i as u32,
            name: (*name).to_owned(),
            layout: layouts[i].info(),
        });
        world.add_model(loco);
    }
    for i in 0..characters {
        let slot = i % names.len();
        let (x, z) = ((i % 16) as f32 * 2.0 - 15.0, (i / 16) as f32 * 2.0 - 15.0);
        let leg = world.models()[slot].leg_length;
        let steering = Steering {
            speed: 1.2 * leg,
            arrive: 0.6 * leg,
        };
        let w = Wander::new(Vec3::new(x, 0.0, z), 2.0, steering, seed + i as u64);
        world.spawn(
            slot,
            Vec3::new(x, 0.0, z),
            Quat::IDENTITY,
            Controller::Wander(w),
        )?;
    }
    let hz = 60.0f32;
    let welcome = ServerMessage::Welcome {
        version: wire::VERSION,
        world: 1,
        tick: 0,
        tick_hz: hz,
        terrain,
        models,
    }
    .to_json();
    let mut writer = FrameWriter::new();
    let mut frame = CharacterFrame::default();
    let mut previous: HashMap<u32, Quantized> = HashMap::new();
    let mut frames = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        world.step(1.0 / hz);
        let tick = world.tick();
        let baseline = (!previous.is_empty()).then(|| tick - 1);
        writer.begin(&Header {
            world: 1,
            tick,
            server_time_us: (tick as f64 / f64::from(hz) * 1e6) as u64,
            baseline,
        });
        let mut now = HashMap::with_capacity(world.agents().len());
        for a in world.agents() {
            frame.capture_into(&a.character);
            let layout = &layouts[a.model];
            let q = Quantized::from_frame(&frame, layout);
            writer.character(a.id, a.model as u32, &q, layout, previous.get(&a.id))?;
            now.insert(a.id, q);
        }
        frames.push(writer.finish().to_vec());
        previous = now;
    }
    Ok(Recording { welcome, frames })
}

/// The page's per-frame work, replayed.
pub struct Replay {
    client: StreamClient,
    tracks: Tracks,
    clock: Clock,
    hz: f64,
    states: Vec<(u32, u32, CharacterFrame)>,
    posers: HashMap<u32, Poser>,
    list: DrawList,
    width: usize,
    own: Prediction,
    own_frame: CharacterFrame,
    own_poser: Poser,
    own_asset: Asset,
    ground: Box<dyn Ground>,
    up: UpField,
}

impl Replay {
    /// Reads the welcome and sets up its models (built-ins, as the page
    /// does) and our own predicted biped.
    pub fn new(welcome: &str) -> Result<Self, Error> {
        let mut client = StreamClient::new();
        let Control::Welcome(w, models) = client.text(welcome)? else {
            return Err(Error::Invalid(
                "the recording does not start with a welcome".into(),
            ));
        };
        for info in models {
            client.add_asset(info.model, Asset::builtin(&info.name)?)?;
        }
        let (ground, up) = w.terrain.build()?;
        let own_asset = Asset::builtin("biped")?;
        let loco = own_asset.loco.clone();
        let mover = Mover::new(
            Vec3::new(-1.5, 0.0, 1.5),
            Quat::IDENTITY,
            loco.leg_length,
            ground.as_ref(),
            up,
        );
        let own = Prediction::new(loco, mover, 0)?;
        let width = client
            .assets()
            .map(|(_, a)| slots_needed(a.model()))
            .chain(std::iter::once(slots_needed(own_asset.model())))
            .max()
            .unwrap_or(1);
        Ok(Self {
            client,
            tracks: Tracks::default(),
            clock: Clock::default(),
            hz: f64::from(w.tick_hz),
            states: Vec::new(),
            posers: HashMap::new(),
            list: DrawList::default(),
            width,
            own_poser: Poser::new(own_asset.model()),
            own_frame: CharacterFrame::default(),
            own_asset,
            own,
            ground,
            up,
        })
    }

    /// One page frame in which `bytes` arrived (one tick at 60 Hz).
    pub fn frame(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if let Ok(update) = self.client.frame(bytes, &mut self.tracks.spare)? {
            for (id, model, state) in update.characters {
                self.tracks.push(update.tick, id, model, state);
            }
            for id in update.removed {
                self.tracks.remove(id);
            }
        }
        if let Some(newest) = self.tracks.newest_tick {
            self.clock.advance(1.0 / self.hz, self.hz, newest);
        }
        let mut n = 0;
        if let Some(t) = self.clock.now() {
            self.states
                .resize_with(self.tracks.tracks.len(), Default::default);
            for (&id, track) in &self.tracks.tracks {
                let s = &mut self.states[n];
                if track.sample(t, &mut s.2) {
                    (s.0, s.1) = (id, track.model);
                    n += 1;
                }
            }
        }
        self.states.truncate(n);
        // Our own character walks forward, predicted.
        let o = self.own.mover().orientation;
        let forward = o * Vec3::Z;
        let mv = PlayerInput {
            velocity: forward * self.own_asset.loco.leg_length,
            turn: 0.3,
        };
        self.own
            .step(mv, self.ground.as_ref(), self.up, (1.0 / self.hz) as f32);
        self.own_frame.capture_into(self.own.character());
        // Everything into the bone rows.
        self.list.begin(self.width);
        self.list.identity_row();
        for (id, key, state) in &self.states {
            if let Some(asset) = self.client.asset(*key) {
                self.list.posed(&mut self.posers, *id, *key, asset, state);
            }
        }
        self.list.character(
            u32::MAX,
            u32::MAX,
            &self.own_asset,
            &self.own_frame,
            &mut self.own_poser,
        );
        Ok(())
    }

    /// Characters drawn in the last frame (ours included).
    pub fn characters(&self) -> usize {
        self.states.len() + 1
    }

    /// Floats of bone matrices the last frame would upload.
    pub fn bone_floats(&self) -> usize {
        self.list.bones.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recorded_crowd_replays_into_bone_rows_for_every_character() {
        let rec = record(30, 24, 1).unwrap();
        assert_eq!(rec.frames.len(), 24);
        // Deltas after the first frame: much smaller than the keyframe.
        assert!(
            rec.frames[10].len() * 2 < rec.frames[0].len(),
            "{} vs {}",
            rec.frames[10].len(),
            rec.frames[0].len()
        );
        let mut r = Replay::new(&rec.welcome).unwrap();
        for f in &rec.frames {
            r.frame(f).unwrap();
        }
        // Drawn 6 ticks behind: every character is on screen by now.
        assert_eq!(r.characters(), 31);
        assert!(r.bone_floats() >= 31 * 16, "{}", r.bone_floats());
        assert!(r.list.bones.iter().all(|x| x.is_finite()));
        // Our own character walked forward.
        assert!(r.own.mover().position.distance(Vec3::new(-1.5, 0.0, 1.5)) > 0.1);
    }
}
