//! `/api/v1/worlds…`: create and list worlds, spawn and delete
//! characters. Handlers only check and translate; the world's tick thread
//! does the work ([`crate::sim::Command`]).

use super::{error::ApiError, AppState};
use crate::sim::{self, Command, HostedWorld, Owner};
use axum::{
    extract::{Path, State},
    http::{HeaderMap, StatusCode},
    Json,
};
use footfall::world::{
    controller::facing, Controller, Path as Route, Steering, TerrainSpec, Wander,
};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The most worlds one server runs (each has a thread).
pub const MAX_WORLDS: usize = 16;
/// The most waypoints of a path controller.
pub const MAX_WAYPOINTS: usize = 256;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewWorld {
    pub terrain: TerrainSpec,
}

#[derive(Serialize)]
pub struct WorldSummary {
    pub id: u32,
    pub terrain: TerrainSpec,
    pub tick_hz: f32,
    pub tick: u64,
    pub characters: usize,
}

#[derive(Serialize)]
pub struct CharacterSummary {
    pub id: u32,
    pub model: String,
    pub controller: &'static str,
    pub position: [f32; 3],
}

#[derive(Serialize)]
pub struct WorldDetail {
    #[serde(flatten)]
    pub summary: WorldSummary,
    pub character_list: Vec<CharacterSummary>,
}

fn summary(w: &HostedWorld) -> WorldSummary {
    let latest = w.latest();
    WorldSummary {
        id: w.id,
        terrain: w.terrain.clone(),
        tick_hz: w.tick_hz,
        tick: latest.as_ref().map_or(0, |s| s.tick),
        characters: latest.as_ref().map_or(0, |s| s.entries.len()),
    }
}

pub fn find(state: &AppState, id: u32) -> Result<Arc<HostedWorld>, ApiError> {
    state
        .worlds
        .read()
        .ok()
        .and_then(|w| w.get(&id).cloned())
        .ok_or_else(|| {
            ApiError::new(
                StatusCode::NOT_FOUND,
                "unknown_world",
                format!("no world {id} (GET /api/v1/worlds lists them)"),
            )
        })
}

pub async fn create(
    State(state): State<AppState>,
    body: Result<Json<NewWorld>, axum::extract::rejection::JsonRejection>,
) -> Result<(StatusCode, Json<WorldSummary>), ApiError> {
    let Json(req) = body.map_err(ApiError::from_json)?;
    let terrain = req.terrain;
    // Building a big heightfield takes a moment: off the async threads.
    let world = tokio::task::spawn_blocking(move || footfall::world::World::new(terrain))
        .await
        .map_err(ApiError::internal)??;
    let mut worlds = state.worlds.write().map_err(ApiError::internal)?;
    if worlds.len() >= MAX_WORLDS {
        return Err(ApiError::new(
            StatusCode::TOO_MANY_REQUESTS,
            "too_many_worlds",
            format!("this server runs at most {MAX_WORLDS} worlds"),
        ));
    }
    let id = worlds.keys().next_back().map_or(1, |k| k + 1);
    let hosted = HostedWorld::start(id, world, Vec::new(), state.tick_hz, state.metrics.clone())
        .map_err(ApiError::internal)?;
    worlds.insert(id, hosted.clone());
    Ok((StatusCode::CREATED, Json(summary(&hosted))))
}

pub async fn list(State(state): State<AppState>) -> Result<Json<Vec<WorldSummary>>, ApiError> {
    let worlds = state.worlds.read().map_err(ApiError::internal)?;
    Ok(Json(worlds.values().map(|w| summary(w)).collect()))
}

pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<u32>,
) -> Result<Json<WorldDetail>, ApiError> {
    let w = find(&state, id)?;
    let slots = w.layouts();
    let character_list = w
        .latest()
        .map(|s| {
            s.entries
                .iter()
                .map(|e| CharacterSummary {
                    id: e.id,
                    model: slots
                        .get(e.slot as usize)
                        .map_or_else(String::new, |m| m.id.clone()),
                    controller: e.controller,
                    position: e.position.to_array(),
                })
                .collect()
        })
        .unwrap_or_default();
    Ok(Json(WorldDetail {
        summary: summary(&w),
        character_list,
    }))
}

/// `POST /api/v1/worlds/{id}/characters`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewCharacter {
    /// A built-in name or an upload's id.
    pub model: String,
    pub position: [f32; 3],
    pub controller: ControllerKind,
    /// Facing, radians about up from +z (default 0).
    #[serde(default)]
    pub heading: f32,
    /// Wander: the radius round `position` (default 4 leg lengths).
    pub radius: Option<f32>,
    /// Path: the waypoints, walked in a loop (default: a square of side 4
    /// leg lengths from `position`).
    pub waypoints: Option<Vec<[f32; 3]>>,
    /// Wander: the seed of its targets (default: the character count).
    pub seed: Option<u64>,
}

#[derive(Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    Player,
    Wander,
    Path,
}

#[derive(Serialize)]
pub struct Spawned {
    pub id: u32,
    pub control_token: String,
    pub model: String,
    pub controller: &'static str,
}

fn bad(message: String) -> ApiError {
    ApiError::new(StatusCode::BAD_REQUEST, "bad_request", message)
}

pub async fn spawn(
    State(state): State<AppState>,
    Path(id): Path<u32>,
    body: Result<Json<NewCharacter>, axum::extract::rejection::JsonRejection>,
) -> Result<(StatusCode, Json<Spawned>), ApiError> {
    let Json(req) = body.map_err(ApiError::from_json)?;
    let world = find(&state, id)?;
    let position = Vec3::from(req.position);
    let finite = position.is_finite()
        && req.heading.is_finite()
        && position.abs().max_element() < 1e6
        && req
            .radius
            .is_none_or(|r| r.is_finite() && r > 0.0 && r < 1e5);
    if !finite {
        return Err(bad(format!(
            "position (within ±1e6), heading and radius must be finite numbers, got {:?}, {}, {:?}",
            req.position, req.heading, req.radius
        )));
    }
    let waypoints: Option<Vec<Vec3>> = req
        .waypoints
        .as_ref()
        .map(|w| w.iter().map(|p| Vec3::from(*p)).collect());
    if let Some(w) = &waypoints {
        if w.is_empty() || w.len() > MAX_WAYPOINTS || w.iter().any(|p| !p.is_finite()) {
            return Err(bad(format!(
                "waypoints must be 1..={MAX_WAYPOINTS} finite points"
            )));
        }
    }
    // Setting a model up (import, legs, analysis) is blocking work.
    let catalog = state.catalog.clone();
    let data = state.data_dir.clone();
    let model_id = req.model.clone();
    let loco = tokio::task::spawn_blocking(move || catalog.get(&model_id, &data))
        .await
        .map_err(ApiError::internal)??;
    let leg = loco.leg_length;
    let steering = Steering {
        speed: footfall::eval::Scale::of(&loco)?.walk_speed(),
        arrive: 0.6 * leg,
    };
    let count = world.latest().map_or(0, |s| s.entries.len()) as u64;
    let controller = match req.controller {
        ControllerKind::Player => Controller::player(),
        ControllerKind::Wander => Controller::Wander(Wander::new(
            position,
            req.radius.unwrap_or(4.0 * leg),
            steering,
            req.seed.unwrap_or(count),
        )),
        ControllerKind::Path => {
            let s = 4.0 * leg;
            let points = waypoints.unwrap_or_else(|| {
                vec![
                    position + Vec3::new(0.0, 0.0, s),
                    position + Vec3::new(s, 0.0, s),
                    position + Vec3::new(s, 0.0, 0.0),
                    position,
                ]
            });
            Controller::Path(Route::new(points, steering))
        }
    };
    let heading = match (&controller, req.controller) {
        (Controller::Path(p), ControllerKind::Path) if req.heading == 0.0 => {
            facing(position, p.waypoints[0])
        }
        _ => Quat::from_rotation_y(req.heading),
    };
    let kind = controller.kind();
    let (reply, answer) = tokio::sync::oneshot::channel();
    let sent = world.send(Command::Spawn {
        model_id: req.model.clone(),
        loco,
        position,
        heading,
        controller,
        reply,
    });
    let stopped = || {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "world_stopped",
            format!("world {id} is not running"),
        )
    };
    if !sent {
        return Err(stopped());
    }
    let cid = answer
        .await
        .map_err(|_| stopped())?
        .map_err(|m| ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "cannot_spawn", m))?;
    let token = sim::token().map_err(ApiError::internal)?;
    world.owners.lock().map_err(ApiError::internal)?.insert(
        cid,
        Owner {
            token: token.clone(),
            controller: kind,
        },
    );
    Ok((
        StatusCode::CREATED,
        Json(Spawned {
            id: cid,
            control_token: token,
            model: req.model,
            controller: kind,
        }),
    ))
}

/// The bearer token of a request (`Authorization: Bearer TOKEN`).
fn bearer(headers: &HeaderMap) -> Option<&str> {
    headers
        .get(axum::http::header::AUTHORIZATION)?
        .to_str()
        .ok()?
        .strip_prefix("Bearer ")
        .map(str::trim)
}

pub async fn delete(
    State(state): State<AppState>,
    Path((id, cid)): Path<(u32, u32)>,
    headers: HeaderMap,
) -> Result<StatusCode, ApiError> {
    let world = find(&state, id)?;
    let owner = world
        .owners
        .lock()
        .map_err(ApiError::internal)?
        .get(&cid)
        .cloned();
    let Some(owner) = owner else {
        // Characters without an owner (the demo's own) are not deletable
        // either; both read as "not found" to a stranger.
        return Err(ApiError::new(
            StatusCode::NOT_FOUND,
            "unknown_character",
            format!("no character {cid} that was spawned through the API in world {id}"),
        ));
    };
    match bearer(&headers) {
        None => {
            return Err(ApiError::new(
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                "deleting a character needs its control token: Authorization: Bearer TOKEN",
            ))
        }
        Some(t) if !sim::same_token(t, &owner.token) => {
            return Err(ApiError::new(
                StatusCode::FORBIDDEN,
                "forbidden",
                format!("that is not the control token of character {cid}"),
            ))
        }
        Some(_) => {}
    }
    let (reply, answer) = tokio::sync::oneshot::channel();
    if !world.send(Command::Remove { id: cid, reply }) {
        return Err(ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "world_stopped",
            format!("world {id} is not running"),
        ));
    }
    let _ = answer.await;
    world
        .owners
        .lock()
        .map_err(ApiError::internal)?
        .remove(&cid);
    Ok(StatusCode::NO_CONTENT)
}
