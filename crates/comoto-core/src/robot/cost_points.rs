//! Where the costs and the metrics look at an arm: a table of known robot descriptions, by the
//! URDF's robot name, with the points along the arm that the papers planning for them used. Any
//! other arm is looked at at the origin of each actuated joint's child link.

use nalgebra::Point3;

use super::Robot;

/// `(robot name, tip link, [(link, offset in the link's frame)])`.
type Known = (&'static str, &'static str, &'static [(&'static str, [f64; 3])]);

/// The known descriptions.
const KNOWN: &[Known] = &[
    // comoto's built-in KUKA LBR iiwa 14 R820: the CoMOTO paper's points, the origins of
    // `iiwa_link_1..7` of the iiwa_stack description, as offsets in this description's links.
    (
        "lbr_iiwa_14_r820",
        "tool0",
        &[
            ("link_1", [0.0, 0.0, 0.1575]),
            ("link_2", [0.0, 0.0, 0.0]),
            ("link_3", [0.0, 0.0, 0.2045]),
            ("link_4", [0.0, 0.0, 0.0]),
            ("link_5", [0.0, 0.0, 0.1845]),
            ("link_6", [0.0, 0.0, 0.0]),
            ("link_7", [0.0, 0.0, 0.081]),
        ],
    ),
];

impl Robot {
    /// The points along the arm the costs look at, `(link index, offset in the link's frame)`:
    /// the table's for a known description whose chain ends at the table's tip, else the origin of
    /// each actuated joint's child link.
    pub fn cost_points(&self) -> Vec<(usize, Point3<f64>)> {
        KNOWN
            .iter()
            .find(|(name, tip, _)| *name == self.name() && self.links()[self.tip_link()].name == *tip)
            .and_then(|(_, _, points)| points.iter().map(|(link, p)| self.link_index(link).ok().map(|l| (l, Point3::from(*p)))).collect())
            .unwrap_or_else(|| self.joints().iter().map(|j| (j.link, Point3::origin())).collect())
    }
}
