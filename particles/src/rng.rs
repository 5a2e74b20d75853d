//! Counter-based random numbers: the pair noise xi_ij is a pure function of
//! (seed, step, lower tag, higher tag), so xi_ij = xi_ji and nothing depends on thread scheduling.

/// SplitMix64 finaliser (a bijective 64-bit mixer).
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Key of one force evaluation: a hash of (seed, step).
#[inline]
pub fn pair_step_key(seed: u64, step: u64) -> u64 {
    mix64(mix64(seed ^ 0x9e37_79b9_7f4a_7c15) ^ step.wrapping_mul(0xd6e8_feb8_6659_fd93))
}

/// Key of particle `tag` within a force evaluation (computed once per particle and step).
#[inline]
pub fn tag_key(step_key: u64, tag: u64) -> u64 {
    mix64(step_key ^ tag.wrapping_mul(0xa076_1d64_78bd_642f))
}

/// 64-bit hash of the pair (lower tag, higher tag) from the lower tag's key: one mixing per
/// pair in the force loop.
#[inline(always)]
pub fn pair_hash(lower_key: u64, higher_tag: u64) -> u64 {
    mix64(lower_key ^ higher_tag.wrapping_mul(0xe703_7ed1_a0b4_28db))
}

/// 64-bit hash of (seed, step, a, b) with a < b imposed by the caller.
#[inline]
pub fn hash4(seed: u64, step: u64, a: u64, b: u64) -> u64 {
    pair_hash(tag_key(pair_step_key(seed, step), a), b)
}

/// Uniform in [0, 1) from the top 53 bits.
#[inline(always)]
pub fn to_unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Uniform on [-sqrt 3, sqrt 3): zero mean, unit variance.
#[inline(always)]
pub fn unit_uniform(h: u64) -> f64 {
    const S3: f64 = 1.732_050_807_568_877_2;
    S3 * (2.0 * to_unit(h) - 1.0)
}

/// Symmetric pair noise with zero mean and unit variance: uniform on [-sqrt 3, sqrt 3).
#[inline]
pub fn pair_xi(seed: u64, step: u64, tag_i: u64, tag_j: u64) -> f64 {
    let (a, b) = if tag_i < tag_j {
        (tag_i, tag_j)
    } else {
        (tag_j, tag_i)
    };
    unit_uniform(hash4(seed, step, a, b))
}

/// Gaussian pair noise (Box–Muller on two hashes), also symmetric in (i, j).
#[inline]
pub fn pair_gaussian(seed: u64, step: u64, tag_i: u64, tag_j: u64) -> f64 {
    let (a, b) = if tag_i < tag_j {
        (tag_i, tag_j)
    } else {
        (tag_j, tag_i)
    };
    let h = hash4(seed, step, a, b);
    let u1 = 1.0 - to_unit(h);
    let u2 = to_unit(mix64(h ^ 0x5851_f42d_4c95_7f2d));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Small deterministic stream generator for boundary work (insertion positions, velocities).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct StreamRng {
    state: u64,
}

impl StreamRng {
    pub fn new(seed: u64, stream: u64) -> Self {
        Self {
            state: mix64(seed ^ mix64(stream.wrapping_add(0x1234_5678))),
        }
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.state)
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        to_unit(self.next_u64())
    }

    /// Standard normal (Box–Muller).
    pub fn gaussian(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Uniform integer in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }
}
