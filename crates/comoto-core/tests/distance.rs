//! Signed distances against closed-form references, and their joint gradients against central
//! finite differences.

mod common;

use common::{Rng, assert_close, central_difference};
use comoto_core::geometry::{Collider, signed_distance};
use comoto_core::{Obstacle, Robot, Shape};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn sphere_at(c: Point3<f64>, radius: f64) -> Obstacle {
    Obstacle::new(Shape::Sphere { radius }, Isometry3::from_parts(Translation3::from(c.coords), UnitQuaternion::identity())).unwrap()
}

/// Signed distance from `p` to an axis-aligned box centred at the origin (negative inside).
fn sdf_box(p: &Point3<f64>, half: &Vector3<f64>) -> f64 {
    let q = p.coords.abs() - half;
    q.map(|v| v.max(0.0)).norm() + q.max().min(0.0)
}

fn distance_point_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

#[test]
fn distances_to_spheres_match_closed_forms_including_overlap() {
    let mut rng = Rng::new(11);
    let frame = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.3, -0.4, 1.1));
    let (half_length, radius) = (0.2, 0.05);
    let half = Vector3::new(0.1, 0.2, 0.05);
    let cylinder = (0.08, 0.15);
    let shapes = [
        Shape::Capsule { radius, half_length },
        Shape::Box { half_extents: half },
        Shape::Cylinder { radius: cylinder.0, half_length: cylinder.1 },
    ];
    let mut overlaps = 0;
    for shape in shapes {
        // Posed inside its frame too, to exercise both poses.
        let local_pose = Isometry3::new(Vector3::new(0.0, 0.05, 0.0), Vector3::new(0.0, 0.0, 0.4));
        let collider = Collider::new(shape.clone(), local_pose).unwrap();
        for _ in 0..300 {
            let local = Point3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
            let r = rng.range(0.01, 0.1);
            let sphere = sphere_at(frame * local_pose * local, r);
            let expected = match shape {
                Shape::Capsule { .. } => distance_point_segment(&local, &Point3::new(0.0, 0.0, -half_length), &Point3::new(0.0, 0.0, half_length)) - radius,
                Shape::Box { .. } => sdf_box(&local, &half),
                _ => {
                    // A cylinder along z: a 2-D box in (radial distance, z).
                    let radial = Point3::new(local.coords.xy().norm(), local.z, 0.0);
                    sdf_box(&radial, &Vector3::new(cylinder.0, cylinder.1, 1.0))
                }
            } - r;
            overlaps += (expected < 0.0) as usize;
            let sd = signed_distance(&frame, &collider, &Isometry3::identity(), &sphere, 0).unwrap();
            assert_close(sd.distance, expected, 1e-7, "signed distance");
            // The witness points lie on the surfaces, separated along the normal by the distance.
            assert_close((sd.point_link - sd.point_obstacle).dot(&sd.normal), sd.distance, 1e-7, "witness gap");
            assert_close((sd.point_obstacle - sphere.pose().translation.vector).coords.norm(), r, 1e-7, "witness on the sphere");
        }
    }
    assert!(overlaps > 60, "the samples must include overlapping cases ({overlaps})");
}

#[test]
fn capsule_capsule_distance_matches_a_brute_force_search() {
    let mut rng = Rng::new(5);
    let capsule = |r| Shape::Capsule { radius: r, half_length: 0.2 };
    for _ in 0..100 {
        let (ra, rb) = (rng.range(0.02, 0.1), rng.range(0.02, 0.1));
        let pa = Isometry3::new(Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), 0.0), Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), 0.0));
        let pb = Isometry3::new(Vector3::new(0.0, 0.0, rng.range(-0.3, 0.3)), Vector3::new(0.0, rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)));
        let a = Collider::new(capsule(ra), Isometry3::identity()).unwrap();
        let b = Collider::new(capsule(rb), Isometry3::identity()).unwrap();
        let sd = signed_distance(&pa, &a, &pb, &b, 0).unwrap();
        // Brute force over the two segments; where they cross, the separation is only an upper
        // bound of the penetration, so compare separated and shallow cases.
        let segment = |p: &Isometry3<f64>, t: f64| p * Point3::new(0.0, 0.0, 0.2 * (2.0 * t - 1.0));
        let mut best = f64::INFINITY;
        for i in 0..=400 {
            let x = segment(&pa, i as f64 / 400.0);
            best = best.min(distance_point_segment(&x, &segment(&pb, 0.0), &segment(&pb, 1.0)));
        }
        if best > 1e-3 {
            assert!((sd.distance - (best - ra - rb)).abs() < 2e-4, "{} vs {}", sd.distance, best - ra - rb);
        }
    }
}

#[test]
fn distance_gradients_match_finite_differences() {
    let robot = Robot::iiwa14();
    let mut rng = Rng::new(3);
    let cube: Vec<_> = (0..8).map(|i| Point3::new((i & 1) as f64 * 0.2, (i >> 1 & 1) as f64 * 0.3, (i >> 2) as f64 * 0.1)).collect();
    let obstacles = [
        Obstacle::new(Shape::Box { half_extents: Vector3::new(0.15, 0.1, 0.2) }, Isometry3::new(Vector3::new(0.5, 0.1, 0.4), Vector3::new(0.2, 0.1, -0.3))).unwrap(),
        sphere_at(Point3::new(0.3, -0.3, 0.9), 0.12),
        Obstacle::new(Shape::Capsule { radius: 0.1, half_length: 0.3 }, Isometry3::new(Vector3::new(-0.4, 0.3, 0.5), Vector3::new(0.9, 0.0, 0.0))).unwrap(),
        Obstacle::new(Shape::ConvexHull { points: cube }, Isometry3::new(Vector3::new(0.1, 0.4, 0.6), Vector3::new(0.0, 0.5, 0.0))).unwrap(),
    ];
    let mut gradient = vec![0.0; 7];
    let mut overlapping = 0;
    for _ in 0..200 {
        let q = rng.configuration(&robot);
        let link = 1 + (rng.uniform() * 7.0) as usize;
        let obstacle = &obstacles[(rng.uniform() * obstacles.len() as f64) as usize];
        let frames = robot.fk(&q).unwrap();
        let sd = robot.signed_distance_into(&frames, link, obstacle).unwrap().unwrap();
        overlapping += (sd.distance < 0.0) as usize;
        robot.distance_gradient_into(&frames, link, &sd, &mut gradient);
        let distance = |x: &[f64]| robot.signed_distance_into(&robot.fk(x).unwrap(), link, obstacle).unwrap().unwrap().distance;
        for (j, g) in gradient.iter().enumerate() {
            assert_close(*g, central_difference(distance, &q, j, 1e-6), 1e-6, "distance gradient");
        }
    }
    assert!(overlapping >= 3, "the samples must include overlapping cases ({overlapping})");
}

#[test]
fn checked_signed_distance_reports_links_without_geometry() {
    let robot = Robot::iiwa14();
    let tool = robot.link_index("tool0").unwrap();
    let err = robot.signed_distance(&[0.0; 7], tool, &sphere_at(Point3::origin(), 0.1)).unwrap_err();
    assert!(err.to_string().contains("'tool0' has no collision geometry"), "{err}");
}

#[test]
fn degenerate_shapes_are_refused() {
    assert!(Obstacle::new(Shape::Sphere { radius: 0.0 }, Isometry3::identity()).is_err());
    assert!(Obstacle::new(Shape::Capsule { radius: 0.1, half_length: -1.0 }, Isometry3::identity()).is_err());
    assert!(Obstacle::new(Shape::Box { half_extents: Vector3::new(1.0, f64::NAN, 1.0) }, Isometry3::identity()).is_err());
    let flat = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0), Point3::new(1.0, 1.0, 0.0)];
    assert!(Obstacle::new(Shape::ConvexHull { points: flat }, Isometry3::identity()).is_err());
}
