//! Errors as the API renders them: `{"error": {"code", "message"}}` with
//! the status that says whose fault it was.

use axum::{
    http::StatusCode,
    response::{IntoResponse, Response},
    Json,
};
use serde_json::json;

#[derive(Debug)]
pub struct ApiError {
    pub status: StatusCode,
    /// A stable machine-readable code (`payload_too_large`, …).
    pub code: &'static str,
    pub message: String,
}

impl ApiError {
    pub fn new(status: StatusCode, code: &'static str, message: impl Into<String>) -> Self {
        Self {
            status,
            code,
            message: message.into(),
        }
    }

    /// Our fault: logged, and said plainly.
    pub fn internal(e: impl std::fmt::Display) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string())
    }

    /// A JSON body that did not parse or did not fit the request's shape,
    /// with serde's words for where and why.
    pub fn from_json(r: axum::extract::rejection::JsonRejection) -> Self {
        let status = if r.status() == StatusCode::UNSUPPORTED_MEDIA_TYPE {
            StatusCode::UNSUPPORTED_MEDIA_TYPE
        } else {
            StatusCode::BAD_REQUEST
        };
        Self::new(status, "bad_request", r.body_text())
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if self.status.is_server_error() {
            tracing::error!(code = self.code, message = %self.message, "request failed");
        } else {
            tracing::info!(code = self.code, message = %self.message, "request refused");
        }
        let body = json!({"error": {"code": self.code, "message": self.message}});
        (self.status, Json(body)).into_response()
    }
}

/// A library error about an uploaded model, with the status it deserves.
impl From<footfall::Error> for ApiError {
    fn from(e: footfall::Error) -> Self {
        use footfall::Error as E;
        let (status, code) = match &e {
            E::NoSkin | E::NoAnimation => (StatusCode::UNPROCESSABLE_ENTITY, "not_animatable"),
            E::Invalid(_) => (StatusCode::UNPROCESSABLE_ENTITY, "unprocessable"),
            // Well-formed, but needing what we do not implement.
            E::UnsupportedExtension(_) => {
                (StatusCode::UNPROCESSABLE_ENTITY, "unsupported_extension")
            }
            _ => (StatusCode::BAD_REQUEST, "invalid_model"),
        };
        Self::new(status, code, e.to_string())
    }
}
