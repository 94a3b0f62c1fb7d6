//! The medium's rules, one test each.

use super::*;

fn model() -> LinkModel {
    LinkModel {
        latency_ms: Uniform {
            min: 5.0,
            max: 20.0,
        },
        loss: GilbertElliott::independent(0.0),
        duplicate: 0.0,
        reorder: 0.0,
        range_m: None,
        bit_rate_bps: 64_000.0,
    }
}

fn drain<P: Clone>(m: &mut Medium<P>) -> Vec<Delivery<P>> {
    let mut out = Vec::new();
    while let Some(t) = m.poll_timeout() {
        while let Some(d) = m.poll_deliver(t) {
            out.push(d);
        }
    }
    out
}

#[test]
fn frames_beyond_the_range_are_not_heard() {
    let mut m: Medium<u32> = Medium::new(
        LinkModel {
            range_m: Some(500.0),
            ..model()
        },
        1,
    );
    m.set_position(0, Vec2::new(0.0, 0.0));
    m.set_position(1, Vec2::new(499.0, 0.0));
    m.set_position(2, Vec2::new(501.0, 0.0));
    m.join(3); // position unknown: in range
    m.send(0, 7, 30, Time::ZERO);
    let mut to: Vec<NodeId> = drain(&mut m).iter().map(|d| d.to).collect();
    to.sort();
    assert_eq!(to, [1, 3]);
    let s = m.stats();
    assert_eq!((s.frames, s.delivered, s.out_of_range), (1, 2, 1));
}

#[test]
fn bursty_loss_is_independent_per_receiver_and_matches_the_chain() {
    let ge = GilbertElliott {
        loss_good: 0.02,
        loss_bad: 0.9,
        p_good_bad: 0.05,
        p_bad_good: 0.25,
    };
    let mut m: Medium<u32> = Medium::new(
        LinkModel {
            loss: ge,
            bit_rate_bps: 1e12,
            ..model()
        },
        5,
    );
    for n in 0..3 {
        m.join(n);
    }
    let n = 50_000u32;
    for k in 0..n {
        m.send(0, k, 40, Time(k as u64 * 1_000_000));
    }
    let got = drain(&mut m);
    let heard = |r: NodeId| -> Vec<bool> {
        let mut v = vec![false; n as usize];
        for d in got.iter().filter(|d| d.to == r) {
            v[d.payload as usize] = true;
        }
        v
    };
    let (a, b) = (heard(1), heard(2));
    let expected = ge.stationary_loss();
    for v in [&a, &b] {
        let lost = v.iter().filter(|x| !**x).count() as f64 / n as f64;
        assert!((lost - expected).abs() < 0.01, "{lost} vs {expected}");
    }
    // Independent receivers: both lose a frame about as often as the
    // product of their rates, far less often than either alone.
    let both = a.iter().zip(&b).filter(|(x, y)| !**x && !**y).count() as f64 / n as f64;
    assert!((both - expected * expected).abs() < 0.01, "both {both}");
    // Bursty on a pair: a loss after a loss far more often than overall.
    let after = a.windows(2).filter(|w| !w[0] && !w[1]).count() as f64
        / a.windows(2).filter(|w| !w[0]).count() as f64;
    assert!(after > 0.5, "{after} after a loss, {expected} overall");
    assert_eq!(m.stats().lost as usize, 2 * n as usize - got.len());
}

#[test]
fn each_pair_delivers_in_order_unless_reordering_is_injected() {
    let jitter = LinkModel {
        latency_ms: Uniform {
            min: 0.0,
            max: 200.0,
        },
        ..model()
    };
    for (reorder, in_order) in [(0.0, true), (0.3, false)] {
        let mut m: Medium<u32> = Medium::new(LinkModel { reorder, ..jitter }, 9);
        for n in 0..4 {
            m.join(n);
        }
        for k in 0..500 {
            m.send((k % 3) as NodeId, k, 20, Time(k as u64 * 500));
        }
        let got = drain(&mut m);
        assert_eq!(got.len(), 1500);
        let mut last: HashMap<(NodeId, NodeId), u32> = HashMap::new();
        let mut overtaken = 0;
        for d in &got {
            if let Some(prev) = last.insert((d.from, d.to), d.payload) {
                overtaken += (d.payload < prev) as u32;
            }
        }
        assert_eq!(overtaken == 0, in_order, "{overtaken} overtaken");
        assert_eq!(m.stats().reordered > 0, !in_order);
        // Arrival order overall.
        assert!(got.windows(2).all(|w| w[0].at <= w[1].at));
    }
}

#[test]
fn duplicates_arrive_as_often_as_asked() {
    let mut m: Medium<u32> = Medium::new(
        LinkModel {
            duplicate: 0.1,
            ..model()
        },
        2,
    );
    m.join(1);
    for k in 0..20_000 {
        m.send(0, k, 20, Time(k as u64 * 10_000));
    }
    let got = drain(&mut m).len() as f64;
    assert!((got / 20_000.0 - 1.1).abs() < 0.01, "{got}");
    assert_eq!(m.stats().duplicated as f64, got - 20_000.0);
}

/// N frames of L bytes at R bit/s from senders that hear each other take
/// at least N L 8 / R on the air; senders that do not, do not wait.
#[test]
fn frames_queue_on_a_busy_channel_and_only_there() {
    let (n, len, rate) = (60u64, 100usize, 64_000.0);
    let on_air = n as f64 * len as f64 * 8.0 / rate; // 0.75 s
    let last_arrival = |spread_m: f64| {
        let mut m: Medium<u64> = Medium::new(
            LinkModel {
                range_m: Some(1_000.0),
                ..model()
            },
            4,
        );
        // Senders 0..3 at x = 0, spread, 2 spread; each has a receiver
        // beside it (3..6).
        for s in 0..3 {
            let x = s as f64 * spread_m;
            m.set_position(s, Vec2::new(x, 0.0));
            m.set_position(s + 3, Vec2::new(x, 10.0));
        }
        for k in 0..n {
            let s = (k % 3) as NodeId;
            m.send_to(s, &[s + 3], k, len, Time::ZERO);
        }
        let got = drain(&mut m);
        assert_eq!(got.len(), n as usize);
        (got.last().unwrap().at.secs(), m.stats().channel)
    };
    // All in range of each other: one channel.
    let (t, ch) = last_arrival(100.0);
    assert!(t >= on_air, "{t} s < {on_air} s");
    assert!(t <= on_air + 0.021, "{t}");
    assert!((ch.airtime_s - on_air).abs() < 1e-3);
    assert!(ch.wait_s > 0.0 && ch.busiest.frames == n);
    // Out of each other's range: three channels, each a third of the load.
    let (t, ch) = last_arrival(5_000.0);
    assert!(
        t <= on_air / 3.0 + 0.021,
        "{t} s: senders out of range queued"
    );
    assert!(t >= on_air / 3.0);
    assert!(ch.busiest.airtime_fraction > 0.7, "{:?}", ch.busiest);
}

#[test]
fn the_same_seed_gives_the_same_deliveries() {
    let run = |seed: u64| {
        let mut m: Medium<u32> = Medium::new(
            LinkModel {
                loss: GilbertElliott {
                    loss_good: 0.1,
                    loss_bad: 0.7,
                    p_good_bad: 0.1,
                    p_bad_good: 0.3,
                },
                duplicate: 0.1,
                reorder: 0.1,
                range_m: Some(800.0),
                ..model()
            },
            seed,
        );
        for n in 0..6 {
            m.set_position(n, Vec2::new(n as f64 * 300.0, 0.0));
        }
        for k in 0..300 {
            m.send(
                (k % 6) as NodeId,
                k,
                30 + k as usize % 50,
                Time(k as u64 * 3_000),
            );
        }
        drain(&mut m)
    };
    assert_eq!(run(11), run(11));
    assert_ne!(run(11), run(12));
}
