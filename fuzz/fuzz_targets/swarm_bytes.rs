//! Datagrams from peers into a leader's and a follower's companion, as the
//! swarm link delivers them: the verifier, the dialect decode, the roster
//! and status decode and the fleet's bounds, then the drone. The first byte
//! picks raw bytes (cut into datagrams of a size it gives) or a script of
//! validly signed swarm frames; see `firewatch::onboard::fuzz`. The harness
//! panics when an invariant breaks.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    firewatch::onboard::fuzz::fuzz_input(data);
});
