//! The browser's network: the WebSocket (its events queued for the frame
//! loop, tagged by connection so a closed socket's late events are
//! ignored) and `fetch` for the REST calls.

use std::{cell::RefCell, collections::VecDeque, rc::Rc};
use wasm_bindgen::{closure::Closure, JsCast, JsValue};
use wasm_bindgen_futures::JsFuture;
use web_sys::{BinaryType, MessageEvent, WebSocket};

/// Something the network delivered, for the next animation frame.
pub enum NetEvent {
    Open,
    Text(String),
    Binary(Vec<u8>),
    Closed(String),
    /// The visitor's character was spawned: id and control token.
    Spawned(Result<(u32, String), String>),
    /// A measured round trip, ms.
    RoundTrip(f64),
    /// An uploaded model's GLB, for model id.
    Glb(u32, String, Result<Vec<u8>, String>),
    /// A dropped file's upload answered (its file name and bytes; the
    /// HTTP status and body).
    Uploaded(String, Vec<u8>, Result<(u16, Vec<u8>), String>),
    /// The character of a dropped model spawned (file name, answer).
    SpawnedDrop(String, Result<(u16, Vec<u8>), String>),
}

pub type Inbox = Rc<RefCell<VecDeque<(u32, NetEvent)>>>;

/// One connection; dropping it closes the socket and detaches its handlers.
pub struct Socket {
    pub ws: WebSocket,
    _handlers: Vec<Closure<dyn FnMut(JsValue)>>,
}

impl Socket {
    /// Opens `url`; its events go to `inbox` tagged with `generation`.
    pub fn open(url: &str, generation: u32, inbox: &Inbox) -> Result<Socket, String> {
        let ws = WebSocket::new(url).map_err(|e| format!("cannot open {url}: {e:?}"))?;
        ws.set_binary_type(BinaryType::Arraybuffer);
        let push = |inbox: &Inbox| {
            let inbox = inbox.clone();
            move |e: NetEvent| inbox.borrow_mut().push_back((generation, e))
        };
        let p = push(inbox);
        let on_open = Closure::<dyn FnMut(JsValue)>::new(move |_| p(NetEvent::Open));
        let p = push(inbox);
        let on_message = Closure::<dyn FnMut(JsValue)>::new(move |e: JsValue| {
            let data = e.unchecked_into::<MessageEvent>().data();
            if let Some(text) = data.as_string() {
                p(NetEvent::Text(text));
            } else if data.is_instance_of::<js_sys::ArrayBuffer>() {
                p(NetEvent::Binary(js_sys::Uint8Array::new(&data).to_vec()));
            }
        });
        let p = push(inbox);
        let on_close = Closure::<dyn FnMut(JsValue)>::new(move |e: JsValue| {
            let reason = e
                .dyn_ref::<web_sys::CloseEvent>()
                .map(|c| format!("the connection closed (code {})", c.code()))
                .unwrap_or_else(|| "the connection failed".into());
            p(NetEvent::Closed(reason));
        });
        ws.set_onopen(Some(on_open.as_ref().unchecked_ref()));
        ws.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        ws.set_onclose(Some(on_close.as_ref().unchecked_ref()));
        Ok(Socket {
            ws,
            _handlers: vec![on_open, on_message, on_close],
        })
    }

    pub fn send(&self, text: &str) {
        let _ = self.ws.send_with_str(text);
    }
}

impl Drop for Socket {
    fn drop(&mut self) {
        self.ws.set_onopen(None);
        self.ws.set_onmessage(None);
        self.ws.set_onclose(None);
        let _ = self.ws.close();
    }
}

fn js_error(e: JsValue) -> String {
    e.as_string()
        .or_else(|| {
            e.dyn_ref::<js_sys::Error>()
                .map(|e| String::from(e.message()))
        })
        .unwrap_or_else(|| format!("{e:?}"))
}

/// `fetch(url)` with an optional JSON body (POST); the response's status
/// and bytes. Only a network failure is an `Err`.
pub async fn fetch(url: &str, json: Option<&str>) -> Result<(u16, Vec<u8>), String> {
    request(
        url,
        json.map(|b| ("application/json", JsValue::from_str(b))),
    )
    .await
}

/// POSTs `bytes` as `content_type` to `url`: the status and body.
pub async fn post_bytes(
    url: &str,
    content_type: &str,
    bytes: &[u8],
) -> Result<(u16, Vec<u8>), String> {
    let body = js_sys::Uint8Array::from(bytes);
    request(url, Some((content_type, body.into()))).await
}

async fn request(url: &str, body: Option<(&str, JsValue)>) -> Result<(u16, Vec<u8>), String> {
    let window = web_sys::window().ok_or("no window")?;
    let init = web_sys::RequestInit::new();
    if let Some((content_type, body)) = body {
        init.set_method("POST");
        init.set_body(&body);
        let headers = web_sys::Headers::new().map_err(js_error)?;
        headers
            .set("content-type", content_type)
            .map_err(js_error)?;
        init.set_headers(&headers);
    }
    let req = web_sys::Request::new_with_str_and_init(url, &init).map_err(js_error)?;
    let resp: web_sys::Response = JsFuture::from(window.fetch_with_request(&req))
        .await
        .map_err(js_error)?
        .unchecked_into();
    let buf = JsFuture::from(resp.array_buffer().map_err(js_error)?)
        .await
        .map_err(js_error)?;
    Ok((resp.status(), js_sys::Uint8Array::new(&buf).to_vec()))
}
