//! Frame loss on one sender-receiver pair: the Gilbert-Elliott channel, a
//! two-state Markov chain (good, bad) with a loss probability in each state
//! (E. N. Gilbert, "Capacity of a burst-noise channel", Bell System
//! Technical Journal 39(5), 1960; E. O. Elliott, "Estimates of error rates
//! for codes on burst-noise channels", BSTJ 42(5), 1963).
//!
//! Each frame on the pair first moves the chain (good -> bad with
//! `p_good_bad`, bad -> good with `p_bad_good`), then is lost with the loss
//! probability of the state it is in. With `p_good_bad = 0` the chain stays
//! good and the loss is independent, frame by frame, with `loss_good`: the
//! medium's behaviour before bursts were modelled.

use rand::{Rng, RngExt};

/// The parameters of the chain, probabilities per frame on a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GilbertElliott {
    /// Probability of a frame being lost in the good state.
    pub loss_good: f64,
    /// Probability of a frame being lost in the bad state.
    pub loss_bad: f64,
    /// Probability of going from good to bad, per frame.
    pub p_good_bad: f64,
    /// Probability of going from bad to good, per frame (the mean burst is
    /// `1 / p_bad_good` frames long).
    pub p_bad_good: f64,
}

impl GilbertElliott {
    /// Independent loss with probability `p`, no bursts.
    pub fn independent(p: f64) -> GilbertElliott {
        GilbertElliott {
            loss_good: p,
            loss_bad: 1.0,
            p_good_bad: 0.0,
            p_bad_good: 1.0,
        }
    }

    /// Share of frames in the bad state in the long run.
    pub fn stationary_bad(&self) -> f64 {
        let s = self.p_good_bad + self.p_bad_good;
        if s > 0.0 {
            self.p_good_bad / s
        } else {
            0.0
        }
    }

    /// Share of frames lost in the long run.
    pub fn stationary_loss(&self) -> f64 {
        let b = self.stationary_bad();
        (1.0 - b) * self.loss_good + b * self.loss_bad
    }

    /// Move the chain of a pair (`bad` is its state) by one frame and say
    /// whether that frame is lost.
    pub fn lose<R: Rng + ?Sized>(&self, bad: &mut bool, rng: &mut R) -> bool {
        let flip = if *bad {
            self.p_bad_good
        } else {
            self.p_good_bad
        };
        if chance(rng, flip) {
            *bad = !*bad;
        }
        chance(rng, if *bad { self.loss_bad } else { self.loss_good })
    }
}

/// True with probability `p` (clamped to [0, 1]; no draw for 0 or 1).
pub(crate) fn chance<R: Rng + ?Sized>(rng: &mut R, p: f64) -> bool {
    if p >= 1.0 {
        true
    } else if p > 0.0 {
        rng.random_bool(p)
    } else {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::ChaCha8Rng;
    use rand::SeedableRng;

    #[test]
    fn independent_loss_matches_its_probability() {
        let ge = GilbertElliott::independent(0.2);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut bad = false;
        let n = 100_000;
        let lost = (0..n).filter(|_| ge.lose(&mut bad, &mut rng)).count();
        let rate = lost as f64 / n as f64;
        assert!((rate - 0.2).abs() < 0.01, "{rate}");
        assert!(!bad, "no bursts without p_good_bad");
    }

    #[test]
    fn bursts_lose_the_stationary_share_in_runs_of_the_mean_length() {
        let ge = GilbertElliott {
            loss_good: 0.01,
            loss_bad: 0.8,
            p_good_bad: 0.02,
            p_bad_good: 0.2,
        };
        // pi_bad = 0.02 / 0.22 = 0.0909; loss = 0.909 * 0.01 + 0.0909 * 0.8.
        let expected = ge.stationary_loss();
        assert!((expected - 0.0818).abs() < 1e-3, "{expected}");
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut bad = false;
        let n = 400_000;
        let (mut lost, mut bad_frames, mut bursts) = (0usize, 0usize, 0usize);
        for _ in 0..n {
            let was = bad;
            lost += ge.lose(&mut bad, &mut rng) as usize;
            bad_frames += bad as usize;
            bursts += (bad && !was) as usize;
        }
        let rate = lost as f64 / n as f64;
        assert!((rate - expected).abs() < 0.005, "loss {rate} vs {expected}");
        let share = bad_frames as f64 / n as f64;
        assert!((share - ge.stationary_bad()).abs() < 0.005, "bad {share}");
        // Bursts last 1 / p_bad_good = 5 frames on average.
        let mean = bad_frames as f64 / bursts as f64;
        assert!((mean - 5.0).abs() < 0.25, "mean burst {mean}");
        // Losses come in bursts: a loss follows a loss far more often than
        // the overall rate.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut bad = false;
        let seq: Vec<bool> = (0..n).map(|_| ge.lose(&mut bad, &mut rng)).collect();
        let pairs = seq.windows(2).filter(|w| w[0]).count();
        let both = seq.windows(2).filter(|w| w[0] && w[1]).count();
        let after_loss = both as f64 / pairs as f64;
        assert!(
            after_loss > 4.0 * rate,
            "{after_loss} after a loss, {rate} overall"
        );
    }

    #[test]
    fn chance_draws_nothing_at_the_bounds() {
        let mut a = ChaCha8Rng::seed_from_u64(3);
        let mut b = ChaCha8Rng::seed_from_u64(3);
        assert!(!chance(&mut a, 0.0));
        assert!(chance(&mut a, 1.0));
        assert!(chance(&mut a, 2.0));
        assert!(!chance(&mut a, -1.0));
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
