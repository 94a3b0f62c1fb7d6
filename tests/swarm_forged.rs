//! The swarm link over a real UDP socket drops what is not signed with the
//! fleet key: unsigned, forged (wrong key), tampered and replayed frames are
//! counted and never reach the negotiation; a genuine frame does.

use firewatch::coalition::protocol::messages::Assign;
use firewatch::coalition::protocol::{Addr, Message, Transmit};
use firewatch::companion::swarm::{SwarmIn, SwarmLink};
use firewatch::link::signing::{Key, Signer, Timestamp};
use firewatch::link::swarm::{SwarmIds, COMPANION_COMPONENT};
use mavlink::{MavHeader, MavlinkVersion};

const IDS: SwarmIds = SwarmIds::new(3);

fn assign() -> Message {
    Message::Assign(Assign {
        leader: 1,
        follower: 4,
        seq: 7,
        sector: 2,
        x_m: 1500.0,
        y_m: 2500.0,
        orbit_radius_m: 30.0,
    })
}

fn header() -> MavHeader {
    // From leader 1 (system id 2), to follower 4 (system id 8).
    MavHeader {
        system_id: 2,
        component_id: COMPANION_COMPONENT as _,
        sequence: 1,
    }
}

#[tokio::test]
async fn forged_unsigned_tampered_and_replayed_frames_are_dropped() {
    let key = Key::new([7u8; 32]);
    let medium = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let endpoint = format!("udpout:{}", medium.local_addr().unwrap());
    let mut link = SwarmLink::open(&endpoint, key.clone(), IDS, 8)
        .await
        .unwrap();
    let to = link.local_addr().unwrap();
    let msg = IDS
        .encode(&Transmit {
            to: Addr::Follower(4),
            msg: assign(),
        })
        .unwrap();
    let now = || Timestamp::from_system_time(std::time::SystemTime::now());

    // Unsigned.
    let mut unsigned = Vec::new();
    mavlink::write_versioned_msg(&mut unsigned, MavlinkVersion::V2, header(), &msg).unwrap();
    // Signed with another key.
    let forged = Signer::new(Key::new([9u8; 32]), 2)
        .sign(header(), &msg, now())
        .unwrap();
    // Signed right, then one payload byte changed, the checksum made good
    // again.
    let mut signer = Signer::new(key.clone(), 2);
    let mut tampered = signer.sign(header(), &msg, now()).unwrap();
    crate::common::tamper_keeping_crc(&mut tampered, 12, 0x40);
    // Genuine, then the same bytes again (a replay).
    let genuine = signer.sign(header(), &msg, now()).unwrap();
    for frame in [&unsigned, &forged, &tampered, &genuine, &genuine] {
        medium.send_to(frame, to).await.unwrap();
    }
    let got = match tokio::time::timeout(std::time::Duration::from_secs(5), link.recv())
        .await
        .expect("the genuine frame arrives")
    {
        Some(SwarmIn::Negotiation(r)) => r,
        other => panic!("expected the genuine Assign, got {other:?}"),
    };
    assert_eq!(got.msg, assign());
    assert_eq!(got.from, Addr::Leader(1));
    // Nothing else gets through.
    let more = tokio::time::timeout(std::time::Duration::from_millis(300), link.recv()).await;
    assert!(
        more.is_err(),
        "only the genuine frame is delivered: {more:?}"
    );
    let c = link.counters();
    assert_eq!(c.received, 1);
    assert_eq!(c.verify.unsigned, 1, "{c:?}");
    assert_eq!(c.verify.replayed, 1, "{c:?}");
    // The tampered frame fails its signature (its checksum is good), the
    // forged one too.
    assert_eq!(c.verify.bad_signature + c.deframe.bad_crc, 2, "{c:?}");
    assert_eq!(c.rejected(), 4, "{c:?}");
}
