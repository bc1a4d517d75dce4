//! The client side of the stream protocol (docs/PROTOCOL.md), without a
//! socket: text messages in, model announcements out; binary frames in,
//! decoded character states and the acknowledgement to send out. The
//! browser glue feeds it whatever the WebSocket delivers, so everything a
//! hostile or broken server could send is handled (and tested) here.

use crate::assets::Asset;
use footfall::{
    wire::{
        decode_header, decode_into, Baselines, CharacterFrame, ClientMessage, DecodedFrame,
        ModelInfo, ServerMessage,
    },
    world::TerrainSpec,
    Error,
};
use std::collections::BTreeMap;

/// Ticks of baselines kept: the server codes against the newest tick we
/// acknowledged, and half a second of round trip at 60 Hz fits.
pub const BASELINE_TICKS: usize = 32;

/// What the welcome told us.
#[derive(Clone, Debug, PartialEq)]
pub struct Welcome {
    pub world: u32,
    pub tick: u64,
    pub tick_hz: f32,
    pub terrain: TerrainSpec,
}

/// What a text message asks of the viewer.
#[derive(Debug, PartialEq)]
pub enum Control {
    /// The first message: build the terrain, then load `models`.
    Welcome(Welcome, Vec<ModelInfo>),
    /// New models to load (those not yet known).
    Models(Vec<ModelInfo>),
    /// The server refused something we sent (shown, not fatal).
    Refused { code: String, message: String },
    /// The server's mover of a character we drive by moves.
    Moved(Echo),
}

/// A `moved` message: the server's mover of `character` after its move
/// `seq`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Echo {
    pub character: u32,
    pub tick: u64,
    pub seq: u64,
    pub position: glam::Vec3,
    pub orientation: glam::Quat,
    /// Character space.
    pub velocity: glam::Vec3,
}

impl Echo {
    /// The mover it describes, for a model of leg length `leg`.
    pub fn mover(&self, leg: f32) -> footfall::world::Mover {
        footfall::world::Mover {
            position: self.position,
            orientation: self.orientation,
            local_velocity: self.velocity,
            leg,
        }
    }
}

/// One decoded frame's news.
#[derive(Debug, Default)]
pub struct Update {
    pub tick: u64,
    pub server_time_us: u64,
    /// (id, model, state) of every character in the frame.
    pub characters: Vec<(u32, u32, CharacterFrame)>,
    pub removed: Vec<u32>,
    /// The acknowledgement to send back.
    pub ack: String,
}

/// Why a frame was dropped rather than decoded. Neither is an error: the
/// frame is simply not acknowledged, and the server goes on coding
/// against what we did acknowledge (or keyframes, once that is gone).
#[derive(Debug, PartialEq)]
pub enum Skipped {
    /// A model it may use is still loading.
    Loading,
    /// It is a delta against a tick we no longer hold (PROTOCOL.md §5: a
    /// lost baseline is dropped, not fatal).
    LostBaseline(u64),
}

/// The protocol state of one connection.
pub struct StreamClient {
    welcome: Option<Welcome>,
    /// Every model the server announced, by id, and the ones loaded.
    announced: BTreeMap<u32, ModelInfo>,
    assets: BTreeMap<u32, Asset>,
    baselines: Baselines,
    frame: DecodedFrame,
}

impl Default for StreamClient {
    fn default() -> Self {
        Self::new()
    }
}

impl StreamClient {
    pub fn new() -> Self {
        Self {
            welcome: None,
            announced: BTreeMap::new(),
            assets: BTreeMap::new(),
            baselines: Baselines::new(BASELINE_TICKS),
            frame: DecodedFrame::default(),
        }
    }

    pub fn welcome(&self) -> Option<&Welcome> {
        self.welcome.as_ref()
    }

    pub fn asset(&self, model: u32) -> Option<&Asset> {
        self.assets.get(&model)
    }

    pub fn assets(&self) -> impl Iterator<Item = (u32, &Asset)> {
        self.assets.iter().map(|(&k, v)| (k, v))
    }

    /// A text message from the server. The welcome must come first and
    /// only once; its version must be ours.
    pub fn text(&mut self, text: &str) -> Result<Control, Error> {
        let bad = |reason: String| Error::Wire { at: 0, reason };
        match ServerMessage::parse(text)? {
            ServerMessage::Welcome {
                version,
                world,
                tick,
                tick_hz,
                terrain,
                models,
            } => {
                if self.welcome.is_some() {
                    return Err(bad("a second welcome on the same socket".into()));
                }
                if version != footfall::wire::VERSION {
                    return Err(bad(format!(
                        "the server streams frame version {version}, this viewer reads {}",
                        footfall::wire::VERSION
                    )));
                }
                if !(tick_hz.is_finite() && tick_hz > 0.0) {
                    return Err(bad(format!("tick rate {tick_hz} is not positive")));
                }
                self.welcome = Some(Welcome {
                    world,
                    tick,
                    tick_hz,
                    terrain,
                });
                let new = self.announce(models);
                Ok(Control::Welcome(self.welcome.clone().unwrap(), new))
            }
            ServerMessage::Models { models } => {
                if self.welcome.is_none() {
                    return Err(bad("a model list before the welcome".into()));
                }
                Ok(Control::Models(self.announce(models)))
            }
            ServerMessage::Error { code, message } => Ok(Control::Refused { code, message }),
            ServerMessage::Moved {
                character,
                tick,
                seq,
                position,
                orientation,
                velocity,
            } => Ok(Control::Moved(Echo {
                character,
                tick,
                seq,
                position: position.into(),
                orientation: glam::Quat::from_array(orientation).normalize(),
                velocity: velocity.into(),
            })),
        }
    }

    /// Remembers `models`, returning those not announced before.
    fn announce(&mut self, models: Vec<ModelInfo>) -> Vec<ModelInfo> {
        let mut new = Vec::new();
        for m in models {
            if self.announced.insert(m.model, m.clone()).as_ref() != Some(&m) {
                self.assets.remove(&m.model);
                new.push(m);
            }
        }
        new
    }

    /// Adds a loaded model, after checking it is the one the server has.
    pub fn add_asset(&mut self, model: u32, asset: Asset) -> Result<(), Error> {
        let info = self.announced.get(&model).ok_or_else(|| Error::Wire {
            at: 0,
            reason: format!("model {model} was never announced"),
        })?;
        asset.check(&info.layout).map_err(|e| Error::Wire {
            at: 0,
            reason: format!(
                "model {model} ('{}') differs from the server's: {e}",
                info.name
            ),
        })?;
        self.assets.insert(model, asset);
        Ok(())
    }

    /// Whether every announced model is loaded (frames can be decoded).
    pub fn ready(&self) -> bool {
        self.welcome.is_some() && self.announced.keys().all(|m| self.assets.contains_key(m))
    }

    /// A binary frame. `Ok(Err(Skipped))` while models are loading or for
    /// a delta against a tick no longer held (see [`Skipped`]). A frame
    /// that does not decode is an error for the caller to show; the state
    /// stays as it was, so later frames still decode.
    ///
    /// The states are written into buffers taken from `spare` (states the
    /// caller no longer needs), so a steady stream allocates nothing.
    pub fn frame(
        &mut self,
        bytes: &[u8],
        spare: &mut Vec<CharacterFrame>,
    ) -> Result<Result<Update, Skipped>, Error> {
        let Some(welcome) = &self.welcome else {
            return Err(Error::Wire {
                at: 0,
                reason: "a frame before the welcome".into(),
            });
        };
        if !self.ready() {
            return Ok(Err(Skipped::Loading));
        }
        if let Some(b) = decode_header(bytes)?.baseline {
            if !self.baselines.has_tick(b) {
                return Ok(Err(Skipped::LostBaseline(b)));
            }
        }
        let assets = &self.assets;
        let baselines = &self.baselines;
        decode_into(
            bytes,
            &|m| assets.get(&m).map(|a| &a.layout),
            &|t, id| baselines.get(t, id),
            &mut self.frame,
        )?;
        let h = self.frame.header;
        if h.world != welcome.world {
            return Err(Error::Wire {
                at: 2,
                reason: format!(
                    "a frame of world {} on world {}'s stream",
                    h.world, welcome.world
                ),
            });
        }
        self.baselines.record(&self.frame);
        for &id in &self.frame.removed {
            self.baselines.remove(id);
        }
        let characters = self
            .frame
            .characters
            .iter()
            .map(|c| {
                let mut f = spare.pop().unwrap_or_default();
                c.q.to_frame_into(&self.assets[&c.model].layout, &mut f);
                (c.id, c.model, f)
            })
            .collect();
        Ok(Ok(Update {
            tick: h.tick,
            server_time_us: h.server_time_us,
            characters,
            removed: self.frame.removed.clone(),
            ack: ClientMessage::Ack { tick: h.tick }.to_json(),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::wire::{FrameWriter, Header, Layout, Quantized};

    fn welcome_json(layout: &Layout) -> String {
        ServerMessage::Welcome {
            version: footfall::wire::VERSION,
            world: 1,
            tick: 10,
            tick_hz: 60.0,
            terrain: TerrainSpec::Flat,
            models: vec![ModelInfo {
                model: 0,
                name: "biped".into(),
                layout: layout.info(),
            }],
        }
        .to_json()
    }

    /// A server-side frame of one biped standing at `x`.
    fn frame_bytes(
        asset: &Asset,
        tick: u64,
        x: f32,
        baseline: Option<(u64, &Quantized)>,
    ) -> (Vec<u8>, Quantized) {
        let mut ch = footfall::solver::Character::new(&asset.loco).unwrap();
        ch.root_position.x = x;
        let q = Quantized::from_frame(&CharacterFrame::capture(&ch), &asset.layout);
        let mut w = FrameWriter::new();
        w.begin(&Header {
            world: 1,
            tick,
            server_time_us: tick * 16_667,
            baseline: baseline.map(|b| b.0),
        });
        w.character(7, 0, &q, &asset.layout, baseline.map(|b| b.1))
            .unwrap();
        (w.finish().to_vec(), q)
    }

    #[test]
    fn welcome_models_frames_and_acks() {
        let asset = Asset::builtin("biped").unwrap();
        let mut c = StreamClient::new();
        assert!(
            c.frame(&[1, 0], &mut Vec::new()).is_err(),
            "a frame before the welcome"
        );
        let Control::Welcome(w, models) = c.text(&welcome_json(&asset.layout)).unwrap() else {
            panic!("not a welcome")
        };
        assert_eq!((w.world, w.tick_hz), (1, 60.0));
        assert_eq!(models.len(), 1);
        let (bytes, q) = frame_bytes(&asset, 11, 1.5, None);
        assert_eq!(
            c.frame(&bytes, &mut Vec::new()).unwrap().unwrap_err(),
            Skipped::Loading
        );
        c.add_asset(0, asset).unwrap();
        let u = c.frame(&bytes, &mut Vec::new()).unwrap().unwrap();
        assert_eq!(u.tick, 11);
        assert_eq!(u.ack, r#"{"type":"ack","tick":11}"#);
        assert_eq!(u.characters.len(), 1);
        assert!((u.characters[0].2.root_position.x - 1.5).abs() < 1e-3);
        // A delta against the acknowledged tick decodes too.
        let asset = c.asset(0).unwrap();
        let (delta, _) = frame_bytes(asset, 12, 1.6, Some((11, &q)));
        let u = c.frame(&delta, &mut Vec::new()).unwrap().unwrap();
        assert!((u.characters[0].2.root_position.x - 1.6).abs() < 1e-3);
        // A delta against a tick we never decoded is dropped, not fatal,
        // and the next good frame still decodes.
        let asset = c.asset(0).unwrap();
        let (lost, _) = frame_bytes(asset, 13, 1.7, Some((5, &q)));
        assert_eq!(
            c.frame(&lost, &mut Vec::new()).unwrap().unwrap_err(),
            Skipped::LostBaseline(5)
        );
        let asset = c.asset(0).unwrap();
        let (key, _) = frame_bytes(asset, 14, 1.8, None);
        assert!(c.frame(&key, &mut Vec::new()).unwrap().is_ok());
        // A second welcome is refused.
        let again = welcome_json(&c.asset(0).unwrap().layout);
        assert!(c.text(&again).is_err());
    }

    /// Every truncation and a garbled byte of a real frame is an error
    /// (never a panic), and the client decodes the next good frame after.
    #[test]
    fn bad_frames_are_errors_and_the_client_recovers() {
        let asset = Asset::builtin("biped").unwrap();
        let mut c = StreamClient::new();
        c.text(&welcome_json(&asset.layout)).unwrap();
        let (bytes, _) = frame_bytes(&asset, 11, 0.5, None);
        c.add_asset(0, asset).unwrap();
        for cut in 0..bytes.len() {
            assert!(
                c.frame(&bytes[..cut], &mut Vec::new()).is_err(),
                "cut at {cut}"
            );
        }
        let mut garbled = bytes.clone();
        garbled[0] = 9;
        assert!(c.frame(&garbled, &mut Vec::new()).is_err());
        assert!(c.text("{not json").is_err());
        assert!(c.frame(&bytes, &mut Vec::new()).unwrap().is_ok());
    }

    #[test]
    fn a_model_that_differs_from_the_servers_is_refused() {
        let biped = Asset::builtin("biped").unwrap();
        let hexapod = Asset::builtin("hexapod").unwrap();
        let mut c = StreamClient::new();
        c.text(&welcome_json(&biped.layout)).unwrap();
        assert!(c.add_asset(0, hexapod).is_err());
        assert!(c.add_asset(3, biped).is_err(), "never announced");
        assert!(!c.ready());
    }
}
