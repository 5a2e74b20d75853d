//! Structure-of-arrays particle storage with persistent tags.

/// Particle data as separate arrays (unit mass). The order of particles changes when the cell
/// list sorts them; `tag` identifies a particle for its whole life.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub vz: Vec<f64>,
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub fz: Vec<f64>,
    pub tag: Vec<u64>,
    /// Next unused tag.
    pub next_tag: u64,
}

impl Particles {
    pub fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            x: v(),
            y: v(),
            z: v(),
            vx: v(),
            vy: v(),
            vz: v(),
            fx: v(),
            fy: v(),
            fz: v(),
            tag: Vec::with_capacity(n),
            next_tag: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Append a particle with a fresh tag; returns the tag.
    pub fn push(&mut self, pos: [f64; 3], vel: [f64; 3]) -> u64 {
        let t = self.next_tag;
        self.next_tag += 1;
        self.x.push(pos[0]);
        self.y.push(pos[1]);
        self.z.push(pos[2]);
        self.vx.push(vel[0]);
        self.vy.push(vel[1]);
        self.vz.push(vel[2]);
        self.fx.push(0.0);
        self.fy.push(0.0);
        self.fz.push(0.0);
        self.tag.push(t);
        t
    }

    #[inline]
    pub fn pos(&self, i: usize) -> [f64; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }

    #[inline]
    pub fn vel(&self, i: usize) -> [f64; 3] {
        [self.vx[i], self.vy[i], self.vz[i]]
    }

    #[inline]
    pub fn set_pos(&mut self, i: usize, p: [f64; 3]) {
        self.x[i] = p[0];
        self.y[i] = p[1];
        self.z[i] = p[2];
    }

    #[inline]
    pub fn set_vel(&mut self, i: usize, v: [f64; 3]) {
        self.vx[i] = v[0];
        self.vy[i] = v[1];
        self.vz[i] = v[2];
    }

    /// Coordinate array for an axis.
    pub fn coord(&self, axis: usize) -> &[f64] {
        match axis {
            0 => &self.x,
            1 => &self.y,
            _ => &self.z,
        }
    }

    /// Velocity array for an axis.
    pub fn velocity(&self, axis: usize) -> &[f64] {
        match axis {
            0 => &self.vx,
            1 => &self.vy,
            _ => &self.vz,
        }
    }

    /// Total momentum (unit mass).
    pub fn momentum(&self) -> [f64; 3] {
        [
            self.vx.iter().sum(),
            self.vy.iter().sum(),
            self.vz.iter().sum(),
        ]
    }

    /// Kinetic temperature k_B T = sum m v^2 / (3 (N - 1)) in the centre-of-mass frame.
    pub fn temperature(&self) -> f64 {
        let n = self.len() as f64;
        if n < 2.0 {
            return 0.0;
        }
        let p = self.momentum();
        let ke2: f64 = (0..self.len())
            .map(|i| self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i] + self.vz[i] * self.vz[i])
            .sum();
        let com2 = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / n;
        (ke2 - com2) / (3.0 * (n - 1.0))
    }

    /// Bytes held per particle by this storage (capacity based).
    pub fn bytes_per_particle(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let f = std::mem::size_of::<f64>();
        let cap = self.x.capacity()
            + self.y.capacity()
            + self.z.capacity()
            + self.vx.capacity()
            + self.vy.capacity()
            + self.vz.capacity()
            + self.fx.capacity()
            + self.fy.capacity()
            + self.fz.capacity()
            + self.tag.capacity();
        (cap * f) as f64 / self.len() as f64
    }
}
