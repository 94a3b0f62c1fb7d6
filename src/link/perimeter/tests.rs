use super::*;
use proptest::prelude::*;

/// A ring of `n` vertices on a circle (lon/lat degrees), closed.
fn circle(lon: f64, lat: f64, r: f64, n: usize) -> LineString<f64> {
    let mut v: Vec<Coord<f64>> = (0..n)
        .map(|i| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            Coord {
                x: lon + r * a.cos(),
                y: lat + r * a.sin(),
            }
        })
        .collect();
    v.push(v[0]);
    LineString::new(v)
}

/// A fire of 500 vertices: a 450-vertex exterior with a 50-vertex hole.
fn fire() -> MultiPolygon<f64> {
    MultiPolygon::new(vec![Polygon::new(
        circle(-111.68, 35.14, 0.03, 450),
        vec![circle(-111.685, 35.142, 0.005, 50)],
    )])
}

/// A fire with a spot fire: two polygons.
fn two_fires() -> MultiPolygon<f64> {
    let mut m = fire();
    m.0.push(Polygon::new(circle(-111.6, 35.2, 0.01, 40), vec![]));
    m
}

/// `m` with every coordinate rounded to degE7, as it travels.
fn rounded(m: &MultiPolygon<f64>) -> MultiPolygon<f64> {
    use geo::MapCoords;
    m.map_coords(|c| Coord {
        x: deg_e7(c.x) as f64 / 1e7,
        y: deg_e7(c.y) as f64 / 1e7,
    })
}

fn feed(r: &mut Reassembler, sender: u8, chunks: &[FW_PERIMETER_DATA]) -> Vec<Perimeter> {
    chunks
        .iter()
        .filter_map(|c| r.push(sender, c).ok().flatten())
        .collect()
}

#[test]
fn a_500_vertex_fire_with_a_hole_survives_the_trip() {
    let m = fire();
    let chunks = to_chunks(3, &m).unwrap();
    // 450 / 30 = 15 chunks of the exterior, 50 = 30 + 20 of the hole.
    assert_eq!(chunks.len(), 17);
    assert!(chunks
        .iter()
        .all(|c| c.total_vertices == 500 && c.chunk_count == 17 && c.update == 3));
    assert_eq!((chunks[15].ring, chunks[16].vertex_count), (1, 20));
    for c in &chunks {
        let frame = crate::link::signing::signed_len(
            &crate::link::dialect::SwarmMessage::FW_PERIMETER(c.clone()),
        );
        assert!(frame <= crate::link::swarm::MAX_SIGNED_FRAME, "{frame}");
    }
    let mut r = Reassembler::new();
    let got = feed(&mut r, 255, &chunks);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].perimeter, rounded(&m));
    assert_eq!(got[0].update, 3);
    let c = r.counters();
    assert_eq!((c.chunks, c.accepted, c.frames()), (17, 1, 17), "{c:?}");
    assert_eq!(r.in_progress(), 0);
    assert_eq!(r.applied(), Some(3));
}

#[test]
fn chunks_in_any_order_with_repeats_reassemble() {
    let m = two_fires();
    let mut chunks = to_chunks(9, &m).unwrap();
    chunks.reverse();
    let n = chunks.len();
    // Backwards, every other chunk twice, one chunk held back to the end.
    let held = chunks.remove(n / 2);
    let mut order = Vec::new();
    for (i, c) in chunks.iter().enumerate() {
        order.push(c.clone());
        if i % 2 == 0 {
            order.push(c.clone());
        }
    }
    let mut r = Reassembler::new();
    assert!(feed(&mut r, 4, &order).is_empty());
    assert_eq!(r.in_progress(), 1);
    let last = r.push(4, &held).unwrap().unwrap();
    assert_eq!(last.perimeter, rounded(&m));
    let c = r.counters();
    assert_eq!(c.chunks as usize, n);
    assert_eq!(c.duplicates as usize, order.len() - (n - 1), "{c:?}");
    assert_eq!(c.accepted, 1);
    // Repeats after it completed are stale now.
    assert!(matches!(r.push(4, &chunks[0]), Err(Refused::Stale { .. })));
}

fn one_square(update: u32) -> FW_PERIMETER_DATA {
    let square = MultiPolygon::new(vec![Polygon::new(
        LineString::from(vec![(0.0, 0.0), (0.1, 0.0), (0.1, 0.1), (0.0, 0.1)]),
        vec![],
    )]);
    to_chunks(update, &square).unwrap().remove(0)
}

#[test]
fn every_malformed_chunk_is_refused_and_counted() {
    let good = one_square(1);
    let cases: Vec<(&str, FW_PERIMETER_DATA)> = vec![
        (
            "count 0",
            FW_PERIMETER_DATA {
                chunk_count: 0,
                chunk: 0,
                ..good
            },
        ),
        (
            "index past the count",
            FW_PERIMETER_DATA { chunk: 1, ..good },
        ),
        (
            "no vertices",
            FW_PERIMETER_DATA {
                vertex_count: 0,
                ..good
            },
        ),
        (
            "vertices past the array",
            FW_PERIMETER_DATA {
                vertex_count: 31,
                ..good
            },
        ),
        (
            "total 0",
            FW_PERIMETER_DATA {
                total_vertices: 0,
                ..good
            },
        ),
        (
            "total past the cap",
            FW_PERIMETER_DATA {
                total_vertices: 4097,
                chunk_count: 1,
                ..good
            },
        ),
        ("latitude", {
            let mut c = good.clone();
            c.lat[2] = 900_000_001;
            c
        }),
        ("longitude", {
            let mut c = good.clone();
            c.lon[0] = i32::MIN;
            c
        }),
    ];
    let mut r = Reassembler::new();
    for (k, (what, c)) in cases.iter().enumerate() {
        assert!(
            matches!(r.push(1, c), Err(Refused::Malformed(_))),
            "{what} taken"
        );
        assert_eq!(r.counters().malformed as usize, k + 1, "{what}");
    }
    assert_eq!(r.in_progress(), 0);
    // The good one still goes through.
    assert!(r.push(1, &good).unwrap().is_some());
}

#[test]
fn chunks_that_disagree_with_their_update_are_malformed() {
    let m = fire();
    let chunks = to_chunks(5, &m).unwrap();
    let mut r = Reassembler::new();
    r.push(2, &chunks[0]).unwrap();
    let other_count = FW_PERIMETER_DATA {
        chunk_count: 16,
        ..chunks[1]
    };
    let other_total = FW_PERIMETER_DATA {
        total_vertices: 499,
        ..chunks[1]
    };
    assert!(matches!(
        r.push(2, &other_count),
        Err(Refused::Malformed(_))
    ));
    assert!(matches!(
        r.push(2, &other_total),
        Err(Refused::Malformed(_))
    ));
    assert_eq!(r.counters().malformed, 2);
    // The rest completes it.
    assert_eq!(feed(&mut r, 2, &chunks[1..]).len(), 1);
}

#[test]
fn old_and_replayed_updates_are_stale_from_any_sender() {
    let mut r = Reassembler::new();
    assert!(r.push(255, &one_square(10)).unwrap().is_some());
    for (sender, update) in [(255, 10), (255, 9), (3, 10), (3, 2)] {
        assert!(
            matches!(
                r.push(sender, &one_square(update)),
                Err(Refused::Stale { .. })
            ),
            "{sender} {update}"
        );
    }
    assert_eq!(r.counters().stale, 4);
    assert!(r.push(3, &one_square(11)).unwrap().is_some());
    assert_eq!(r.counters().accepted, 2);
}

#[test]
fn a_newer_update_discards_an_older_incomplete_one() {
    let m = fire();
    let old = to_chunks(1, &m).unwrap();
    let new = to_chunks(2, &m).unwrap();
    let mut r = Reassembler::new();
    feed(&mut r, 7, &old[..10]);
    assert_eq!(r.in_progress(), 1);
    r.push(7, &new[0]).unwrap();
    assert_eq!((r.in_progress(), r.counters().superseded), (1, 1));
    // The rest of the old one comes late: stale.
    assert!(feed(&mut r, 7, &old[10..]).is_empty());
    assert_eq!(r.counters().stale as usize, old.len() - 10);
    assert_eq!(feed(&mut r, 7, &new[1..]).len(), 1);
}

#[test]
fn updates_in_progress_are_bounded() {
    let m = fire();
    let mut r = Reassembler::new();
    for sender in 1..=10u8 {
        let chunks = to_chunks(100 + sender as u32, &m).unwrap();
        r.push(sender, &chunks[0]).unwrap();
        assert!(r.in_progress() <= MAX_IN_PROGRESS);
    }
    assert_eq!(r.counters().superseded as usize, 10 - MAX_IN_PROGRESS);
    // An older sender's update is gone; the newest completes.
    let chunks = to_chunks(110, &m).unwrap();
    assert_eq!(feed(&mut r, 10, &chunks[1..]).len(), 1);
    // Completing 110 discards what is in progress below it.
    assert_eq!(r.in_progress(), 0);
}

#[test]
fn rings_that_are_no_polygon_are_invalid() {
    // A bow tie: the exterior crosses itself.
    let bow = FW_PERIMETER_DATA {
        update: 1,
        total_vertices: 4,
        chunk: 0,
        chunk_count: 1,
        vertex_count: 4,
        lat: std::array::from_fn(|i| [0, 1_000_000, 0, 1_000_000].get(i).copied().unwrap_or(0)),
        lon: std::array::from_fn(|i| [0, 1_000_000, 1_000_000, 0].get(i).copied().unwrap_or(0)),
        ..Default::default()
    };
    // Three vertices, two of them the same.
    let flat = FW_PERIMETER_DATA {
        vertex_count: 3,
        total_vertices: 3,
        lat: [0; 30],
        ..bow
    };
    let mut lon = [0; 30];
    lon[2] = 5;
    let flat = FW_PERIMETER_DATA { lon, ..flat };
    // A hole before its exterior.
    let hole_first = FW_PERIMETER_DATA {
        ring: 1,
        ..one_square(1)
    };
    // Polygon 1 with no polygon 0.
    let skipped = FW_PERIMETER_DATA {
        polygon: 1,
        ..one_square(1)
    };
    // A hole outside its exterior.
    let mut outside = to_chunks(
        1,
        &MultiPolygon::new(vec![Polygon::new(
            circle(0.0, 0.0, 0.1, 10),
            vec![circle(1.0, 1.0, 0.05, 10)],
        )]),
    )
    .unwrap();
    let mut r = Reassembler::new();
    for (k, c) in [bow, flat, hole_first, skipped].iter().enumerate() {
        assert!(
            matches!(r.push(1, c), Err(Refused::Invalid { .. })),
            "case {k}"
        );
    }
    outside.iter_mut().for_each(|c| c.update = 2);
    assert!(r.push(1, &outside[0]).unwrap().is_none());
    assert!(matches!(
        r.push(1, &outside[1]),
        Err(Refused::Invalid { .. })
    ));
    let c = r.counters();
    assert_eq!((c.invalid, c.accepted, c.chunks), (5, 0, 6), "{c:?}");
    assert_eq!(r.applied(), None);
}

#[test]
fn chunks_holding_more_than_the_total_are_malformed() {
    let m = fire();
    let mut chunks = to_chunks(1, &m).unwrap();
    chunks.iter_mut().for_each(|c| c.total_vertices = 400);
    let mut r = Reassembler::new();
    let got = feed(&mut r, 1, &chunks);
    assert!(got.is_empty());
    assert!(r.counters().malformed > 0);
}

#[test]
fn what_cannot_be_chunked_says_why() {
    assert_eq!(
        to_chunks(1, &MultiPolygon::new(vec![])),
        Err(ChunkError::Empty)
    );
    let big = MultiPolygon::new(vec![Polygon::new(circle(0.0, 0.0, 1.0, 5000), vec![])]);
    assert_eq!(
        to_chunks(1, &big),
        Err(ChunkError::TooManyVertices { vertices: 5000 })
    );
    let far = MultiPolygon::new(vec![Polygon::new(circle(179.95, 0.0, 0.1, 8), vec![])]);
    assert!(matches!(
        to_chunks(1, &far),
        Err(ChunkError::OutOfRange { .. })
    ));
    // 300 triangles need 300 chunks.
    let many = MultiPolygon::new(
        (0..300)
            .map(|i| Polygon::new(circle(i as f64 * 0.1, 0.0, 0.01, 3), vec![]))
            .collect(),
    );
    assert!(matches!(
        to_chunks(1, &many),
        Err(ChunkError::TooManyParts { .. }) | Err(ChunkError::TooManyChunks { .. })
    ));
}

fn any_chunk() -> impl Strategy<Value = FW_PERIMETER_DATA> {
    (
        (0u32..4, any::<u16>(), any::<u8>(), any::<u8>()),
        (0u8..3, 0u8..3, any::<u8>()),
        prop::array::uniform30(prop_oneof![9 => -10i32..10, 1 => any::<i32>()]),
        prop::array::uniform30(prop_oneof![9 => -10i32..10, 1 => any::<i32>()]),
    )
        .prop_map(
            |((update, total, chunk, count), (polygon, ring, vertex_count), lat, lon)| {
                FW_PERIMETER_DATA {
                    update,
                    lat,
                    lon,
                    total_vertices: total % 64,
                    chunk: chunk % 5,
                    chunk_count: count % 5,
                    polygon,
                    ring,
                    vertex_count: vertex_count % 33,
                }
            },
        )
}

proptest! {
    #[test]
    fn no_chunk_panics_and_every_one_is_counted_once(
        chunks in prop::collection::vec((0u8..3, any_chunk()), 0..200)
    ) {
        let mut r = Reassembler::new();
        for (sender, c) in &chunks {
            let _ = r.push(*sender, c);
            prop_assert!(r.in_progress() <= MAX_IN_PROGRESS);
        }
        prop_assert_eq!(r.counters().frames() as usize, chunks.len());
    }
}
