mod global_transform;
mod transform;

pub use global_transform::GlobalTransform;
pub use transform::Transform;
