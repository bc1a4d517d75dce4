//! The fixed-rate loop of one world.
//!
//! Tick n is due at `start + n / tick_hz`: deadlines come from the tick
//! count, not from summed sleeps, so the rate never drifts. A late tick
//! runs at once; when the world is more than [`MAX_CATCH_UP`] ticks
//! behind (a stall, or more characters than the machine can solve), the
//! missed ticks are skipped and counted (`ticks_shed`) instead of being
//! run back to back: the world slows down, it never spirals.

use super::{snapshot::Snapshot, Command, HostedWorld, ModelSlot};
use footfall::{wire::Layout, world::World};
use rayon::prelude::*;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

/// Ticks a world may run late before it skips ahead.
pub const MAX_CATCH_UP: u64 = 3;
/// Commands applied per tick at most (the rest wait for the next tick), so
/// a flood of requests cannot stall a tick.
const MAX_COMMANDS: usize = 1024;

pub fn run(hosted: Arc<HostedWorld>, mut world: World, commands: mpsc::Receiver<Command>) {
    let hz = f64::from(hosted.tick_hz);
    let dt = (1.0 / hz) as f32;
    let start = Instant::now();
    // Ticks run, and the tick slot (deadline index) the next one is due in.
    let mut slot: u64 = 0;
    let mut characters = 0i64;
    // An old snapshot's buffers, to capture the next one into.
    let mut recycled = None;
    while !hosted.stopped() {
        let due = start + Duration::from_secs_f64(slot as f64 / hz);
        let now = Instant::now();
        if now < due {
            std::thread::sleep(due - now);
        } else {
            let behind = ((now - due).as_secs_f64() * hz) as u64;
            if behind > MAX_CATCH_UP {
                hosted.metrics.ticks_shed.inc_by(behind);
                slot += behind;
            }
        }
        let t0 = Instant::now();
        apply(&hosted, &mut world, &commands);
        world.step_with(dt, |agents, one| agents.par_iter_mut().for_each(one));
        let layouts = hosted.layouts();
        let snapshot = Snapshot::capture(&world, &layouts, dt, recycled.take());
        recycled = hosted.publish(Arc::new(snapshot));
        let spent = t0.elapsed();
        hosted.metrics.tick_seconds.observe(spent.as_secs_f64());
        hosted.metrics.ticks.inc();
        if spent.as_secs_f64() > 1.0 / hz {
            hosted.metrics.ticks_overrun.inc();
        }
        let n = world.agents().len() as i64;
        hosted.metrics.characters.inc_by(n - characters);
        characters = n;
        slot += 1;
    }
    hosted.metrics.characters.dec_by(characters);
}

fn apply(hosted: &HostedWorld, world: &mut World, commands: &mpsc::Receiver<Command>) {
    for _ in 0..MAX_COMMANDS {
        let Ok(c) = commands.try_recv() else { return };
        match c {
            Command::Spawn {
                model_id,
                loco,
                position,
                heading,
                controller,
                reply,
            } => {
                let before = world.models().len();
                // A model must have a wire layout before a character of it
                // exists; the layout is checked before the world takes it.
                let layout = match Layout::new(&loco) {
                    Ok(l) => l,
                    Err(e) => {
                        let _ = reply.send(Err(e.to_string()));
                        continue;
                    }
                };
                let slot = world.add_model(loco);
                if world.models().len() > before {
                    if let Ok(mut m) = hosted.models.write() {
                        m.push(ModelSlot {
                            id: model_id,
                            layout: Arc::new(layout),
                        });
                    }
                }
                let r = world
                    .spawn(slot, position, heading, controller)
                    .map_err(|e| e.to_string());
                let _ = reply.send(r);
            }
            Command::Remove { id, reply } => {
                let _ = reply.send(world.remove(id));
            }
            Command::Input { id, input } => {
                // The stream task checked the token; a character removed
                // meanwhile simply ignores it.
                let _ = world.set_input(id, input);
            }
            Command::Moves {
                id,
                first,
                moves,
                refused,
            } => {
                if let Err(e) = world.queue_moves(id, first, &moves) {
                    // The socket may be gone or its queue full: the
                    // refusal is advice, never worth blocking a tick for.
                    let _ = refused.try_send(e.to_string());
                }
            }
        }
    }
}
