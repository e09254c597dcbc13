//! What the adapters' headless tests share (feature `test-support`, and this crate's own tests):
//! running frames until an answer arrives.

use std::time::{Duration, Instant};

use bevy::ecs::message::MessageCursor;
use bevy::prelude::*;

/// The longest a test waits for an answer before it fails.
pub const WAIT: Duration = Duration::from_secs(60);

/// A reader of `M` messages with its own cursor: each message once, however many frames it stays
/// in the buffer.
#[derive(Debug)]
pub struct Reader<M: Message>(MessageCursor<M>);

impl<M: Message + Clone> Reader<M> {
    /// Reads from the oldest message still buffered.
    pub fn new() -> Self {
        Reader(MessageCursor::default())
    }

    /// Reads only what is written from now on.
    pub fn from_now(app: &App) -> Self {
        Reader(app.world().resource::<Messages<M>>().get_cursor_current())
    }

    /// Runs frames until an `M` this reader has not read arrives; fails the test after [`WAIT`].
    pub fn wait(&mut self, app: &mut App) -> M {
        let start = Instant::now();
        loop {
            app.update();
            let messages = app.world().resource::<Messages<M>>();
            if let Some(m) = self.0.read(messages).next() {
                return m.clone();
            }
            assert!(
                start.elapsed() < WAIT,
                "no {} within {} s",
                std::any::type_name::<M>(),
                WAIT.as_secs()
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

impl<M: Message + Clone> Default for Reader<M> {
    fn default() -> Self {
        Reader::new()
    }
}

/// Runs frames until an `M` arrives, the oldest still buffered first; fails after [`WAIT`].
pub fn wait_for<M: Message + Clone>(app: &mut App) -> M {
    Reader::new().wait(app)
}
