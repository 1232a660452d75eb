//! Plain data shared by the operations: frames, boxes, masks, target facts.

mod facts;
mod frame;
mod mask;
mod pixel_box;

pub use facts::{Attribute, Fact, TargetFacts};
pub use frame::FrameRef;
pub use mask::BinaryMask;
pub use pixel_box::PixelBox;
