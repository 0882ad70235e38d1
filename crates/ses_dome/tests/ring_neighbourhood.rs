//! `Dome::ring_neighbourhood` against hop counts from a plain full breadth-first search.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use ses_dome::{Dome, NodeId, RingNode};
use std::collections::VecDeque;

/// A raw node id (valid on the largest dome).
fn id(raw: u32) -> NodeId {
    NodeId::try_from(raw).expect("a node id")
}

fn dome(frequency: u32) -> Dome {
    Dome::new(frequency).expect("valid frequency")
}

/// Reference: hops from `centre` to every node by a full BFS, then the nodes within
/// `max_hops`, ordered by (hops, id).
fn reference(dome: &Dome, centre: NodeId, max_hops: u32) -> Vec<RingNode> {
    let mut hops = vec![u32::MAX; dome.node_count()];
    hops[centre.index()] = 0;
    let mut queue = VecDeque::from([centre]);
    while let Some(v) = queue.pop_front() {
        for &w in dome.neighbours(v) {
            if hops[w.index()] == u32::MAX {
                hops[w.index()] = hops[v.index()] + 1;
                queue.push_back(w);
            }
        }
    }
    let mut reached: Vec<RingNode> = hops
        .iter()
        .enumerate()
        .filter(|&(_, &h)| h <= max_hops)
        .map(|(k, &h)| RingNode { node: id(k as u32), hops: h })
        .collect();
    reached.sort_by_key(|r| (r.hops, r.node));
    reached
}

#[test]
fn matches_full_bfs_for_every_centre_of_small_domes() {
    for frequency in 1..=4 {
        let dome = dome(frequency);
        for centre in dome.nodes().iter().map(|n| n.id) {
            for max_hops in 0..=(3 * frequency + 1) {
                assert_eq!(
                    dome.ring_neighbourhood(centre, max_hops),
                    reference(&dome, centre, max_hops),
                    "N = {frequency}, centre {centre}, k = {max_hops}"
                );
            }
        }
    }
}

#[test]
fn matches_full_bfs_for_random_centres_of_larger_domes() {
    let mut rng = SmallRng::seed_from_u64(7);
    for frequency in [14, 40] {
        let dome = dome(frequency);
        for _ in 0..200 {
            let centre = id(rng.random_range(0..dome.node_count() as u32));
            let max_hops = rng.random_range(0..=8);
            assert_eq!(dome.ring_neighbourhood(centre, max_hops), reference(&dome, centre, max_hops));
        }
    }
}

#[test]
fn sizes_around_six_and_five_neighbour_nodes() {
    let dome = dome(14);
    let size = |centre: NodeId, k: u32| dome.ring_neighbourhood(centre, k).len();
    let six = dome.nodes().iter().find(|n| dome.neighbours(n.id).len() == 6 && n.ring == 20).expect("a six-node");
    assert_eq!([0, 1, 2].map(|k| size(six.id, k)), [1, 7, 19]);
    for five in dome.nodes().iter().filter(|n| dome.neighbours(n.id).len() == 5) {
        assert_eq!([0, 1, 2].map(|k| size(five.id, k)), [1, 6, 16], "corner {}", five.id);
    }
    // The zenith is a corner.
    assert_eq!(size(id(0), 1), 6);
}

#[test]
fn centre_comes_first_then_hops_then_id() {
    let dome = dome(6);
    let centre = id(100);
    let reached = dome.ring_neighbourhood(centre, 3);
    assert_eq!(reached[0], RingNode { node: centre, hops: 0 });
    assert!(reached.windows(2).all(|pair| (pair[0].hops, pair[0].node) < (pair[1].hops, pair[1].node)));
    assert!(reached[1..7].iter().all(|r| r.hops == 1 && dome.neighbours(centre).contains(&r.node)));
}

#[test]
fn large_hop_counts_reach_everything_once() {
    let dome = dome(5);
    let reached = dome.ring_neighbourhood(id(0), u32::MAX);
    assert_eq!(reached.len(), dome.node_count());
    // The nadir is the one node 3N hops from the zenith.
    assert_eq!(reached.last(), Some(&RingNode { node: id(dome.node_count() as u32 - 1), hops: 15 }));
    for node in dome.nodes() {
        let hops = reached.iter().find(|r| r.node == node.id).map(|r| r.hops);
        assert_eq!(hops, Some(node.ring), "ring of {} is its hop count from the zenith", node.id);
    }
}

#[test]
fn unknown_centre_gives_nothing() {
    let dome = dome(2);
    assert!(dome.ring_neighbourhood(id(42), 2).is_empty());
    assert!(dome.ring_neighbourhood(id(655_361), 0).is_empty());
}
