//! The NYU40 semantic label set (Gupta, Arbeláez & Malik, CVPR 2013, the 40-class mapping of
//! NYU Depth v2), as Structured3D uses it. Id 0 is "unknown".

/// The ids VISPI's stages act on.
pub const UNKNOWN: u8 = 0;
pub const WALL: u8 = 1;
pub const FLOOR: u8 = 2;
pub const DOOR: u8 = 8;
pub const WINDOW: u8 = 9;
pub const CEILING: u8 = 22;
pub const LAMP: u8 = 35;

/// The class names, indexed by id.
pub const NAMES: [&str; 41] = [
    "unknown",
    "wall",
    "floor",
    "cabinet",
    "bed",
    "chair",
    "sofa",
    "table",
    "door",
    "window",
    "bookshelf",
    "picture",
    "counter",
    "blinds",
    "desk",
    "shelves",
    "curtain",
    "dresser",
    "pillow",
    "mirror",
    "floor mat",
    "clothes",
    "ceiling",
    "books",
    "refrigerator",
    "television",
    "paper",
    "towel",
    "shower curtain",
    "box",
    "whiteboard",
    "person",
    "night stand",
    "toilet",
    "sink",
    "lamp",
    "bathtub",
    "bag",
    "otherstructure",
    "otherfurniture",
    "otherprop",
];

/// The name of a label id, `None` beyond 40.
pub fn name(id: u8) -> Option<&'static str> {
    NAMES.get(usize::from(id)).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_match_names() {
        assert_eq!(name(WALL), Some("wall"));
        assert_eq!(name(FLOOR), Some("floor"));
        assert_eq!(name(DOOR), Some("door"));
        assert_eq!(name(WINDOW), Some("window"));
        assert_eq!(name(CEILING), Some("ceiling"));
        assert_eq!(name(LAMP), Some("lamp"));
        assert_eq!(name(UNKNOWN), Some("unknown"));
        assert_eq!(name(41), None);
    }
}
