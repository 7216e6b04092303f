//! Reference samplers used as baselines and in tests.

mod density;
mod uniform;
