//! What acts on the vehicle from outside, as composable models evaluated once per
//! integration substep with the time and the plant state.
//!
//! A model implements [`Disturbance`]: [`Disturbance::sample`] returns the [`Exogenous`]
//! inputs (wind at the vehicle, an angular acceleration on the rate dynamics, and an
//! extra body force and moment), which the plant holds over the substep (zero-order hold;
//! the wind acts through the plant's own aerodynamic model, evaluated in every RK4
//! stage). Stochastic models keep their state (filter memory, generator) inside, apart
//! from their configuration, and start again with [`Disturbance::reset`].
//!
//! Models compose: a tuple `(A, B)`, an array `[D; N]` and an `Option<D>` are models
//! whose inputs are the sums. The models here:
//!
//! * [`Constant`]: the paper's constant angular acceleration d (eqs. 22-24);
//! * [`MeanWind`]: a steady wind (NED, m/s);
//! * [`Gust`]: a discrete 1-cos gust, the full up-and-down gust of CS-25.341 or the
//!   ramp-and-hold of MIL-HDBK-1797;
//! * [`Dryden`]: Dryden turbulence of MIL-F-8785C at low altitude, as a frozen field
//!   advected past the vehicle, its shaping filters discretised exactly.
//!
//! Events of a flight ([`DisturbanceChange`]) switch them in mid-flight.

use crate::error::{Error, Problem, each3, finite, non_negative, positive};
use crate::rng::Rng;
use crate::vehicle::{Exogenous, PlantState};
use crate::{Real, c};
use nalgebra::{Vector2, Vector3};

/// A change to the disturbance models in mid-flight (an event of the flight plan).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DisturbanceChange<T: Real> {
    /// Every [`Constant`] becomes this angular acceleration (rad/s²).
    AngularAcceleration(Vector3<T>),
    /// Every [`MeanWind`] becomes this wind (NED, m/s).
    MeanWind(Vector3<T>),
}

/// A disturbance model (see the module docs).
pub trait Disturbance<T: Real> {
    /// The inputs at `time` (s) in plant state `state`, called once per integration
    /// substep in time order.
    fn sample(&mut self, time: T, state: &PlantState<T>) -> Exogenous<T>;

    /// Apply a change in mid-flight; models it does not concern ignore it.
    fn apply(&mut self, _change: &DisturbanceChange<T>) {}

    /// Back to the state at the start of a flight (the same realisation again).
    fn reset(&mut self) {}
}

impl<T: Real, D: Disturbance<T> + ?Sized> Disturbance<T> for &mut D {
    fn sample(&mut self, time: T, state: &PlantState<T>) -> Exogenous<T> {
        (**self).sample(time, state)
    }
    fn apply(&mut self, change: &DisturbanceChange<T>) {
        (**self).apply(change)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
}

/// No disturbance at all.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoDisturbance;

impl<T: Real> Disturbance<T> for NoDisturbance {
    fn sample(&mut self, _time: T, _state: &PlantState<T>) -> Exogenous<T> {
        Exogenous::none()
    }
}

impl<T: Real, A: Disturbance<T>, B: Disturbance<T>> Disturbance<T> for (A, B) {
    fn sample(&mut self, time: T, state: &PlantState<T>) -> Exogenous<T> {
        self.0.sample(time, state).plus(&self.1.sample(time, state))
    }
    fn apply(&mut self, change: &DisturbanceChange<T>) {
        self.0.apply(change);
        self.1.apply(change);
    }
    fn reset(&mut self) {
        self.0.reset();
        self.1.reset();
    }
}

impl<T: Real, D: Disturbance<T>, const N: usize> Disturbance<T> for [D; N] {
    fn sample(&mut self, time: T, state: &PlantState<T>) -> Exogenous<T> {
        let mut sum = Exogenous::none();
        for d in self.iter_mut() {
            sum = sum.plus(&d.sample(time, state));
        }
        sum
    }
    fn apply(&mut self, change: &DisturbanceChange<T>) {
        for d in self.iter_mut() {
            d.apply(change);
        }
    }
    fn reset(&mut self) {
        for d in self.iter_mut() {
            d.reset();
        }
    }
}

impl<T: Real, D: Disturbance<T>> Disturbance<T> for Option<D> {
    fn sample(&mut self, time: T, state: &PlantState<T>) -> Exogenous<T> {
        match self {
            Some(d) => d.sample(time, state),
            None => Exogenous::none(),
        }
    }
    fn apply(&mut self, change: &DisturbanceChange<T>) {
        if let Some(d) = self {
            d.apply(change);
        }
    }
    fn reset(&mut self) {
        if let Some(d) = self {
            d.reset();
        }
    }
}

/// The paper's disturbance: a constant angular acceleration (d_p, d_q, d_r) on the rate
/// dynamics (rad/s², eqs. 22-24). [`DisturbanceChange::AngularAcceleration`] replaces it;
/// [`Disturbance::reset`] restores the initial value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant<T: Real> {
    initial: Vector3<T>,
    current: Vector3<T>,
}

impl<T: Real> Constant<T> {
    /// The constant d (rad/s²), checked finite (field `"disturbance"`).
    pub fn new(d: Vector3<T>) -> Result<Self, Error> {
        for i in 0..3 {
            finite("disturbance", d[i])?;
        }
        Ok(Constant {
            initial: d,
            current: d,
        })
    }

    /// The value in force.
    pub fn value(&self) -> Vector3<T> {
        self.current
    }
}

impl<T: Real> Disturbance<T> for Constant<T> {
    fn sample(&mut self, _time: T, _state: &PlantState<T>) -> Exogenous<T> {
        Exogenous::angular_acceleration(self.current)
    }
    fn apply(&mut self, change: &DisturbanceChange<T>) {
        if let DisturbanceChange::AngularAcceleration(d) = change {
            self.current = *d;
        }
    }
    fn reset(&mut self) {
        self.current = self.initial;
    }
}

/// A steady wind, NED (m/s): the velocity of the air, so a wind *from* the north is
/// (−V, 0, 0). [`DisturbanceChange::MeanWind`] replaces it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanWind<T: Real> {
    initial: Vector3<T>,
    current: Vector3<T>,
}

impl<T: Real> MeanWind<T> {
    /// The wind (NED, m/s), checked finite (fields `"north"`, `"east"`, `"down"`).
    pub fn new(wind: Vector3<T>) -> Result<Self, Error> {
        each3(["north", "east", "down"], &wind, finite)?;
        Ok(MeanWind {
            initial: wind,
            current: wind,
        })
    }
}

impl<T: Real> Disturbance<T> for MeanWind<T> {
    fn sample(&mut self, _time: T, _state: &PlantState<T>) -> Exogenous<T> {
        Exogenous::wind(self.current)
    }
    fn apply(&mut self, change: &DisturbanceChange<T>) {
        if let DisturbanceChange::MeanWind(w) = change {
            self.current = *w;
        }
    }
    fn reset(&mut self) {
        self.current = self.initial;
    }
}

/// The shape of a discrete gust in the distance s penetrated since its onset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GustShape {
    /// CS-25.341: U(s) = U/2 (1 − cos(π s / H)) for 0 ≤ s ≤ 2H, zero outside: up to the
    /// amplitude U at s = H and back down.
    FullCosine,
    /// MIL-HDBK-1797 discrete gust (the usual "discrete wind gust" block):
    /// U/2 (1 − cos(π s / H)) for 0 ≤ s ≤ H, then U held.
    RampHold,
}

/// A discrete 1-cos gust, per NED axis: from `onset` (s) the vehicle penetrates the gust
/// at `speed` (m/s), so s = speed · (t − onset); axis k has amplitude `amplitude[k]` (m/s)
/// and gust length H_k = `length[k]` (m; the gradient distance of CS-25.341).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gust<T: Real> {
    shape: GustShape,
    onset: T,
    amplitude: Vector3<T>,
    length: Vector3<T>,
    speed: T,
}

impl<T: Real> Gust<T> {
    /// Validate and build, the one place a gust is checked (bare fields `"onset"`,
    /// `"amplitude[k]"`, `"length[k]"`, `"speed"`: finite; lengths and speed strictly
    /// positive).
    pub fn new(
        shape: GustShape,
        onset: T,
        amplitude: Vector3<T>,
        length: Vector3<T>,
        speed: T,
    ) -> Result<Self, Error> {
        finite("onset", onset)?;
        each3(crate::components!("amplitude"), &amplitude, finite)?;
        each3(crate::components!("length"), &length, positive)?;
        positive("speed", speed)?;
        Ok(Gust {
            shape,
            onset,
            amplitude,
            length,
            speed,
        })
    }

    /// The shape.
    pub fn shape(&self) -> GustShape {
        self.shape
    }

    /// Onset (s).
    pub fn onset(&self) -> T {
        self.onset
    }

    /// Amplitude per NED axis (m/s).
    pub fn amplitude(&self) -> Vector3<T> {
        self.amplitude
    }

    /// Gust length H per NED axis (m).
    pub fn length(&self) -> Vector3<T> {
        self.length
    }

    /// Penetration speed (m/s).
    pub fn speed(&self) -> T {
        self.speed
    }

    /// The gust velocity (NED, m/s) at time `t`.
    pub fn at(&self, t: T) -> Vector3<T> {
        let s = self.speed * (t - self.onset);
        let half = c::<T>(0.5);
        Vector3::from_fn(|k, _| {
            let h = self.length[k];
            let a = self.amplitude[k];
            if s < T::zero() {
                return T::zero();
            }
            match self.shape {
                GustShape::FullCosine if s <= h * c(2.0) => {
                    a * half * (T::one() - (T::pi() * s / h).cos())
                }
                GustShape::FullCosine => T::zero(),
                GustShape::RampHold if s <= h => a * half * (T::one() - (T::pi() * s / h).cos()),
                GustShape::RampHold => a,
            }
        })
    }
}

impl<T: Real> Disturbance<T> for Gust<T> {
    fn sample(&mut self, time: T, _state: &PlantState<T>) -> Exogenous<T> {
        Exogenous::wind(self.at(time))
    }
}

/// Up to `N` gusts; only those present are evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gusts<T: Real, const N: usize> {
    gusts: [Option<Gust<T>>; N],
    len: usize,
}

impl<T: Real, const N: usize> Gusts<T, N> {
    /// The gusts `gusts` (field `"gusts"`, [`Problem::WrongSize`] when more than `N`).
    pub fn new(gusts: &[Gust<T>]) -> Result<Self, Error> {
        if gusts.len() > N {
            return Err(Error::invalid("gusts", Problem::WrongSize));
        }
        let mut set = [None; N];
        for (slot, g) in set.iter_mut().zip(gusts) {
            *slot = Some(*g);
        }
        Ok(Gusts {
            gusts: set,
            len: gusts.len(),
        })
    }
}

impl<T: Real, const N: usize> Disturbance<T> for Gusts<T, N> {
    fn sample(&mut self, time: T, _state: &PlantState<T>) -> Exogenous<T> {
        let mut wind = Vector3::zeros();
        for g in self.gusts[..self.len].iter().flatten() {
            wind += g.at(time);
        }
        Exogenous::wind(wind)
    }
}

/// One foot in metres.
pub const FOOT: f64 = 0.3048;
/// One knot in m/s.
pub const KNOT: f64 = 1852.0 / 3600.0;
/// W20 (wind speed at 20 ft) of MIL-F-8785C for light, moderate and severe turbulence:
/// 15, 30 and 45 kt, in m/s. Written kt · 1852 / 3600 (not kt · [`KNOT`], which differs
/// in the last bit at 45 kt): the values Python has always flown.
pub const W20_LIGHT: f64 = 15.0 * 1852.0 / 3600.0;
/// Moderate turbulence, 30 kt (m/s).
pub const W20_MODERATE: f64 = 30.0 * 1852.0 / 3600.0;
/// Severe turbulence, 45 kt (m/s).
pub const W20_SEVERE: f64 = 45.0 * 1852.0 / 3600.0;
/// The low-altitude Dryden model holds for 10 ft ≤ h ≤ 1000 ft (m).
pub const DRYDEN_ALTITUDE_RANGE: (f64, f64) = (10.0 * FOOT, 1000.0 * FOOT);
/// Largest speed (m/s) a [`DrydenConfig`] takes, for the airspeeds and W20 alike: the speed
/// of sound at sea level. MIL-F-8785C's forms are for subsonic flight, and far beyond it
/// the shaping filters' coefficients overflow into NaN.
pub const DRYDEN_MAX_SPEED: f64 = 343.0;
/// The named intensities of MIL-F-8785C and their W20 (m/s).
pub const W20_BY_INTENSITY: [(&str, f64); 3] = [
    ("light", W20_LIGHT),
    ("moderate", W20_MODERATE),
    ("severe", W20_SEVERE),
];

/// Configuration of [`Dryden`] turbulence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenConfig<T: Real> {
    /// Altitude above ground h (m), within [`DRYDEN_ALTITUDE_RANGE`].
    pub altitude: T,
    /// Wind speed at 20 ft, W20 (m/s): [`W20_LIGHT`], [`W20_MODERATE`], [`W20_SEVERE`].
    pub wind_speed_20ft: T,
    /// Speed at which the frozen field is advected past the vehicle V (m/s), usually the
    /// airspeed; raised to `min_airspeed` near hover.
    pub airspeed: T,
    /// Floor of V (m/s, > 0): at V → 0 the frozen field would stop changing.
    pub min_airspeed: T,
    /// Heading (rad from north, towards east) of the longitudinal axis u of the
    /// turbulence, usually the direction the mean wind blows towards; v is 90 deg to its
    /// right and w is down.
    pub direction: T,
    /// Seed of the white noise.
    pub seed: u64,
}

/// Scales and lengths derived from a [`DrydenConfig`] (MIL-F-8785C, low altitude).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenScales<T: Real> {
    /// (σ_u, σ_v, σ_w) (m/s).
    pub sigma: Vector3<T>,
    /// (L_u, L_v, L_w) (m).
    pub length: Vector3<T>,
    /// The advection speed V actually used (m/s).
    pub speed: T,
}

impl<T: Real> DrydenConfig<T> {
    /// Check every field, the one place a turbulence configuration is checked (errors
    /// name the bare field): `"altitude"` outside [`DRYDEN_ALTITUDE_RANGE`]
    /// ([`Problem::OutOfRange`]), `"wind_speed_20ft"` or `"airspeed"` negative,
    /// `"min_airspeed"` not positive, any of the three above [`DRYDEN_MAX_SPEED`]
    /// ([`Problem::OutOfRange`]), `"direction"` or anything else not finite.
    pub fn validated(self) -> Result<Self, Error> {
        let h = finite("altitude", self.altitude)?;
        let (lo, hi) = DRYDEN_ALTITUDE_RANGE;
        if h < c(lo) || h > c(hi) {
            return Err(Error::invalid("altitude", Problem::OutOfRange));
        }
        non_negative("wind_speed_20ft", self.wind_speed_20ft)?;
        non_negative("airspeed", self.airspeed)?;
        positive("min_airspeed", self.min_airspeed)?;
        for (field, v) in [
            ("wind_speed_20ft", self.wind_speed_20ft),
            ("airspeed", self.airspeed),
            ("min_airspeed", self.min_airspeed),
        ] {
            if v > c(DRYDEN_MAX_SPEED) {
                return Err(Error::invalid(field, Problem::OutOfRange));
            }
        }
        finite("direction", self.direction)?;
        Ok(self)
    }

    /// MIL-F-8785C, h < 1000 ft (h in ft): L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
    /// σ_w = 0.1 W20, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4. Errors: those of
    /// [`DrydenConfig::validated`].
    pub fn scales(&self) -> Result<DrydenScales<T>, Error> {
        let h = self.validated()?.altitude;
        let h_ft = h / c(FOOT);
        let base = c::<T>(0.177) + c::<T>(0.000823) * h_ft;
        let l_uv = h_ft / base.powf(c(1.2)) * c(FOOT);
        let sigma_w = c::<T>(0.1) * self.wind_speed_20ft;
        let sigma_uv = sigma_w / base.powf(c(0.4));
        Ok(DrydenScales {
            sigma: Vector3::new(sigma_uv, sigma_uv, sigma_w),
            length: Vector3::new(l_uv, l_uv, h),
            speed: self.airspeed.max(self.min_airspeed),
        })
    }
}

/// ∫₀¹ uᵏ e^(−x u) du for k = 0, 1, 2 (x ≥ 0): by its series for x < 1 (no cancellation),
/// in closed form beyond.
fn exp_moments<T: Real>(x: T) -> [T; 3] {
    if x < T::one() {
        let mut out = [T::zero(); 3];
        let mut term = T::one(); // (−x)^j / j!
        for j in 0..24 {
            for (k, o) in out.iter_mut().enumerate() {
                *o += term / c::<T>((k + j + 1) as f64);
            }
            term = term * (-x) / c::<T>((j + 1) as f64);
        }
        out
    } else {
        let e = (-x).exp();
        let one = T::one();
        let two = c::<T>(2.0);
        [
            (one - e) / x,
            (one - e * (one + x)) / (x * x),
            (two - e * (two + two * x + x * x)) / (x * x * x),
        ]
    }
}

/// One exactly discretised Dryden shaping filter driven by white noise of intensity π
/// (so that the one-sided output spectrum in rad/s is the Dryden Φ(ω) and the output
/// variance σ²).
///
/// Longitudinal (first order): H_u(s) = σ √(2L/(πV)) / (1 + τ s), τ = L/V, realised as
/// ẋ₁ = −x₁/τ + w, y = (σ √(2L/(πV)) / τ) x₁.
/// Lateral and vertical (second order): H(s) = σ √(L/(πV)) (1 + √3 τ s) / (1 + τ s)²,
/// realised as the cascade ẋ₁ = −a x₁ + w, ẋ₂ = −a x₂ + x₁ (a = 1/τ), whose output is
/// y = (σ √(L/(πV)) / τ²) (√3 τ x₁ + (1 − √3) x₂).
/// Over a step h: Φ = e^(−ah) [[1, 0], [h, 1]] and the noise covariance
/// Q = π [[I₀, I₁], [I₁, I₂]], I_k = ∫₀ʰ sᵏ e^(−2as) ds, exactly; the state starts from
/// the stationary distribution P = π [[1/(2a), 1/(4a²)], [1/(4a²), 1/(4a³)]].
#[derive(Debug, Clone, Copy, PartialEq)]
struct ShapingFilter<T: Real> {
    second_order: bool,
    decay: T,
    step: T,
    /// Lower Cholesky factor of Q (entries l11, l21, l22).
    q_chol: [T; 3],
    /// Lower Cholesky factor of the stationary P.
    p_chol: [T; 3],
    output: Vector2<T>,
}

impl<T: Real> ShapingFilter<T> {
    fn new(second_order: bool, sigma: T, length: T, speed: T, step: T) -> Self {
        let pi = T::pi();
        let tau = length / speed;
        let a = T::one() / tau;
        let x = c::<T>(2.0) * a * step;
        let [j0, j1, j2] = exp_moments(x);
        let (i0, i1, i2) = (step * j0, step * step * j1, step * step * step * j2);
        let chol = |m11: T, m12: T, m22: T| {
            let l11 = m11.sqrt();
            let l21 = if l11 > T::zero() {
                m12 / l11
            } else {
                T::zero()
            };
            [l11, l21, (m22 - l21 * l21).max(T::zero()).sqrt()]
        };
        let four = c::<T>(4.0);
        let (output, q_chol, p_chol) = if second_order {
            let g = sigma * (length / (pi * speed)).sqrt() / (tau * tau);
            (
                Vector2::new(
                    g * c::<T>(3.0).sqrt() * tau,
                    g * (T::one() - c::<T>(3.0).sqrt()),
                ),
                chol(pi * i0, pi * i1, pi * i2),
                chol(
                    pi / (c::<T>(2.0) * a),
                    pi / (four * a * a),
                    pi / (four * a * a * a),
                ),
            )
        } else {
            let g = sigma * (c::<T>(2.0) * length / (pi * speed)).sqrt() / tau;
            (
                Vector2::new(g, T::zero()),
                chol(pi * i0, T::zero(), T::zero()),
                chol(pi / (c::<T>(2.0) * a), T::zero(), T::zero()),
            )
        };
        ShapingFilter {
            second_order,
            decay: (-a * step).exp(),
            step,
            q_chol,
            p_chol,
            output,
        }
    }

    fn draw(l: &[T; 3], rng: &mut Rng, second_order: bool) -> Vector2<T> {
        let n1: T = rng.normal();
        let n2: T = if second_order {
            rng.normal()
        } else {
            T::zero()
        };
        Vector2::new(l[0] * n1, l[1] * n1 + l[2] * n2)
    }

    fn stationary(&self, rng: &mut Rng) -> Vector2<T> {
        Self::draw(&self.p_chol, rng, self.second_order)
    }

    fn advance(&self, x: &Vector2<T>, rng: &mut Rng) -> Vector2<T> {
        let propagated = Vector2::new(x.x, x.y + self.step * x.x) * self.decay;
        propagated + Self::draw(&self.q_chol, rng, self.second_order)
    }
}

/// Dryden turbulence (MIL-F-8785C, low altitude) as a frozen field advected past the
/// vehicle at V = max(airspeed, min_airspeed): three independent shaping filters (u, v,
/// w; see the docs of the private `ShapingFilter`) advanced on a fixed time grid of
/// `step`, their outputs rotated from the turbulence axes (u along `direction`, v to its
/// right, w down) to NED. [`Disturbance::sample`] at time t advances the filters to the
/// grid point nearest t (by as many steps as needed; a jump of more than 10⁶ steps draws
/// afresh from the stationary distribution, which is exact for a stationary process).
/// Configuration ([`DrydenConfig`], the filters) is kept apart from the state (filter
/// memory, generator, time); [`Disturbance::reset`] restarts the same realisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dryden<T: Real> {
    config: DrydenConfig<T>,
    scales: DrydenScales<T>,
    filters: [ShapingFilter<T>; 3],
    /// sin and cos of the direction.
    heading: (T, T),
    state: DrydenState<T>,
}

/// The state of [`Dryden`] turbulence.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DrydenState<T: Real> {
    rng: Rng,
    x: [Vector2<T>; 3],
    /// Grid index of `x`; `None` before the first sample.
    index: Option<u64>,
}

impl<T: Real> Dryden<T> {
    /// Validate (see [`DrydenConfig::validated`]; `"step"` must be positive) and
    /// build, sampling on a grid of `step` (s), usually the plant's integration step.
    pub fn new(config: DrydenConfig<T>, step: T) -> Result<Self, Error> {
        let scales = config.scales()?;
        positive("step", step)?;
        let v = scales.speed;
        let filters = [
            ShapingFilter::new(false, scales.sigma.x, scales.length.x, v, step),
            ShapingFilter::new(true, scales.sigma.y, scales.length.y, v, step),
            ShapingFilter::new(true, scales.sigma.z, scales.length.z, v, step),
        ];
        let mut d = Dryden {
            config,
            scales,
            filters,
            heading: config.direction.sin_cos(),
            state: DrydenState {
                rng: Rng::new(config.seed),
                x: [Vector2::zeros(); 3],
                index: None,
            },
        };
        d.reset();
        Ok(d)
    }

    /// The configuration.
    pub fn config(&self) -> &DrydenConfig<T> {
        &self.config
    }

    /// σ, L and V in use.
    pub fn scales(&self) -> &DrydenScales<T> {
        &self.scales
    }

    /// The turbulence velocity (NED, m/s) at `time`, advancing the state.
    pub fn velocity(&mut self, time: T) -> Vector3<T> {
        const MAX_STEPS: u64 = 1_000_000;
        let step = self.filters[0].step;
        let target = (time / step).round().max(T::zero());
        let target = nalgebra::try_convert::<T, f64>(target).unwrap_or(0.0) as u64;
        let s = &mut self.state;
        match s.index {
            Some(i) if target <= i => {}
            Some(i) if target - i <= MAX_STEPS => {
                for _ in i..target {
                    for (x, f) in s.x.iter_mut().zip(&self.filters) {
                        *x = f.advance(x, &mut s.rng);
                    }
                }
                s.index = Some(target);
            }
            _ => {
                for (x, f) in s.x.iter_mut().zip(&self.filters) {
                    *x = f.stationary(&mut s.rng);
                }
                s.index = Some(target);
            }
        }
        let axes = Vector3::from_fn(|k, _| self.filters[k].output.dot(&s.x[k]));
        let (sin, cos) = self.heading;
        Vector3::new(
            cos * axes.x - sin * axes.y,
            sin * axes.x + cos * axes.y,
            axes.z,
        )
    }
}

impl<T: Real> Disturbance<T> for Dryden<T> {
    fn sample(&mut self, time: T, _state: &PlantState<T>) -> Exogenous<T> {
        Exogenous::wind(self.velocity(time))
    }
    fn reset(&mut self) {
        self.state.rng = Rng::new(self.config.seed);
        self.state.x = [Vector2::zeros(); 3];
        self.state.index = None;
    }
}
