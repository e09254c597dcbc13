//! # inference: the panorama network's runtime
//!
//! VISPI runs its multi-task network through ONNX Runtime, loaded at run time (`ort`'s
//! `load-dynamic`): Debian packages no ONNX Runtime and nothing may be downloaded while building,
//! so the shared library comes from PyPI's `onnxruntime` wheel, installed by README's setup command.
//! This crate finds that library, loads it without ever panicking, and (as the inference issue
//! lands) checks models against the contract and runs them.
//!
//! Where the library is looked for, in order ([`runtime::candidates`]):
//! 1. `ORT_DYLIB_PATH`, when set (an override: nothing else is tried);
//! 2. next to the running executable;
//! 3. the project's cache, `$XDG_CACHE_HOME/vispi/onnxruntime/` (or `~/.cache/vispi/onnxruntime/`),
//!    where the setup command puts it.

pub mod runtime;

pub use runtime::{InferenceError, Runtime, RuntimeInfo};
