//! A convex hull whose support function climbs its vertex graph from the last answer, instead of
//! scanning every vertex as parry's `ConvexPolyhedron` does: on the 120 to 400 vertex hulls of
//! arm meshes, the support points GJK asks for dominate the planner's distance queries.

use std::sync::atomic::{AtomicU32, Ordering};

use parry3d_f64::math::Vector;
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};

/// A convex polytope's vertices and their neighbours along its edges.
#[derive(Debug)]
pub struct ClimbingHull {
    points: Vec<Vector>,
    /// The neighbours of vertex `v` are `neighbours[offsets[v]..offsets[v + 1]]`.
    offsets: Vec<usize>,
    neighbours: Vec<u32>,
    /// Where the next climb starts: the last support vertex (any vertex is a correct start).
    start: AtomicU32,
}

impl ClimbingHull {
    /// The vertex graph of `polyhedron`, from the boundary of each of its faces.
    pub fn new(polyhedron: &ConvexPolyhedron) -> Self {
        let points = polyhedron.points().to_vec();
        let mut adjacent = vec![Vec::new(); points.len()];
        for face in polyhedron.faces() {
            let first = face.first_vertex_or_edge as usize;
            let ring = &polyhedron.vertices_adj_to_face()[first..first + face.num_vertices_or_edges as usize];
            for (k, &a) in ring.iter().enumerate() {
                let b = ring[(k + 1) % ring.len()];
                adjacent[a as usize].push(b);
                adjacent[b as usize].push(a);
            }
        }
        let (mut offsets, mut neighbours) = (vec![0], Vec::new());
        for mut list in adjacent {
            list.sort_unstable();
            list.dedup();
            neighbours.extend(list);
            offsets.push(neighbours.len());
        }
        Self { points, offsets, neighbours, start: AtomicU32::new(0) }
    }
}

impl SupportMap for ClimbingHull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        // On a convex polytope a vertex that no neighbour improves on is a support vertex.
        let mut best = self.start.load(Ordering::Relaxed) as usize;
        let mut best_dot = self.points[best].dot(dir);
        loop {
            let current = best;
            for &n in &self.neighbours[self.offsets[current]..self.offsets[current + 1]] {
                let dot = self.points[n as usize].dot(dir);
                if dot > best_dot {
                    (best, best_dot) = (n as usize, dot);
                }
            }
            if best == current {
                break;
            }
        }
        self.start.store(best as u32, Ordering::Relaxed);
        self.points[best]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn climbing_finds_the_same_support_point_as_a_scan() {
        // Points on a squashed sphere and inside it: the hull keeps the outer ones.
        let mut points = Vec::new();
        for i in 0..400 {
            let (u, v) = (i as f64 * 0.618_034 % 1.0, (i as f64 * 0.414_213) % 1.0);
            let (theta, z) = (u * std::f64::consts::TAU, 2.0 * v - 1.0);
            let r = (1.0 - z * z).sqrt() * if i % 7 == 0 { 0.5 } else { 1.0 };
            points.push(Vector::new(r * theta.cos(), 0.4 * r * theta.sin(), 0.7 * z));
        }
        let polyhedron = ConvexPolyhedron::from_convex_hull(&points).unwrap();
        let hull = ClimbingHull::new(&polyhedron);
        for k in 0..500 {
            let a = k as f64 * 2.399_963;
            let dir = Vector::new(a.cos() * (k as f64 * 0.37).sin(), a.sin() * (k as f64 * 0.37).sin(), (k as f64 * 0.37).cos());
            let expected = polyhedron.local_support_point(dir).dot(dir);
            assert!((hull.local_support_point(dir).dot(dir) - expected).abs() < 1e-12, "direction {dir:?}");
        }
    }
}
