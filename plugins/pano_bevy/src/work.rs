//! Work off the frame, done one way by every adapter: a request message starts a job on Bevy's
//! `AsyncComputeTaskPool` ([`Work::start`]), the job's task sits on an entity of its own (with
//! whatever the answer needs to say), a collect system polls it once a frame without waiting
//! ([`Work::poll`]) and answers with a message; the entity goes when the answer is written, and
//! despawning it earlier cancels the job.
//!
//! Every such entity also carries [`Working`], whatever its job, so one query tells whether
//! anything runs and what (the editor keeps its window drawing and names it in the status bar).

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};

/// On every entity whose job runs: what it does, as a person reads it ("reading the signals").
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct Working(pub &'static str);

/// A job's task, giving `T` when it is done. Its entity has [`Working`] too.
#[derive(Component, Debug)]
pub struct Work<T: Send + Sync + 'static>(Task<T>);

impl<T: Send + Sync + 'static> Work<T> {
    /// `job` started on the async compute pool, with the [`Working`] line that says it.
    pub fn start(what: &'static str, job: impl FnOnce() -> T + Send + 'static) -> (Self, Working) {
        let task = AsyncComputeTaskPool::get().spawn(async move { job() });
        (Work(task), Working(what))
    }

    /// The job's output once it is done; `None` while it runs. Call it until it answers once,
    /// then despawn the entity.
    pub fn poll(&mut self) -> Option<T> {
        check_ready(&mut self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job answers through `poll` once done, and its entity says what it does meanwhile.
    #[test]
    fn a_job_runs_off_the_frame_and_answers_once() {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins);
        let (gate, wait) = std::sync::mpsc::channel::<()>();
        let entity = app
            .world_mut()
            .spawn(Work::start("counting", move || {
                wait.recv().ok();
                6 * 7
            }))
            .id();
        app.update();
        let mut work = app.world_mut().get_mut::<Work<i32>>(entity);
        assert_eq!(work.as_mut().and_then(|w| w.poll()), None, "still running");
        assert_eq!(
            app.world().get::<Working>(entity),
            Some(&Working("counting"))
        );
        gate.send(()).ok();
        let start = std::time::Instant::now();
        let answer = loop {
            app.update();
            let mut work = app.world_mut().get_mut::<Work<i32>>(entity);
            if let Some(answer) = work.as_mut().and_then(|w| w.poll()) {
                break answer;
            }
            assert!(start.elapsed().as_secs() < 30, "no answer in 30 s");
        };
        assert_eq!(answer, 42);
    }
}
