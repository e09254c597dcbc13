//! # inference: the panorama network's runtime
//!
//! VISPI runs its multi-task network through ONNX Runtime, loaded at run time (`ort`'s
//! `load-dynamic`): Debian packages no ONNX Runtime and nothing may be downloaded while building,
//! so the shared library comes from PyPI's `onnxruntime` wheel, installed by README's setup command.
//! This crate finds that library and loads it without ever panicking ([`runtime`]), checks models
//! against the contract ([`contract`]), and runs a panorama through one ([`model`]): area filter
//! in, one run, outputs back to the panorama's size as a [`pano::Bundle`].
//!
//! Where the library is looked for, in order ([`runtime::candidates`]):
//! 1. `ORT_DYLIB_PATH`, when set (an override: nothing else is tried);
//! 2. next to the running executable;
//! 3. the project's cache, `$XDG_CACHE_HOME/vispi/onnxruntime/` (or `~/.cache/vispi/onnxruntime/`),
//!    where the setup command puts it.
//!
//! Sessions use the CUDA execution provider when the loaded library has it (PyPI's
//! `onnxruntime-gpu` build), the CPU otherwise; the thread count is an option.
//!
//! | module | what |
//! |---|---|
//! | [`runtime`] | finding and loading ONNX Runtime, the crate's errors |
//! | [`contract`] | the model contract: names, ranks, channels, metadata |
//! | [`model`] | sessions, pre- and post-processing, stage timings, the default model |
//! | [`io`] | reading the photograph, writing the bundle |
//! | [`parity`] | the PyTorch ↔ ONNX Runtime parity check of exported models |
//! | [`resample`] | area, bilinear and nearest resampling with longitude wrap-around |

pub mod contract;
pub mod io;
pub mod model;
pub mod parity;
pub mod resample;
pub mod runtime;

pub use contract::{Contract, Head};
pub use model::{Inference, Model, ModelOptions, Stage};
pub use runtime::{InferenceError, Runtime, RuntimeInfo};
