//! The winit window layer: the only module that touches winit.
