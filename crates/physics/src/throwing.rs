//! A device throwing an object: what both devices need besides their own parameters.

use crate::object::ObjectParams;

/// A device (`DeviceA`, `DeviceB`) throwing an object: the object, where and when, and
/// the device itself. SI units throughout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Throwing<D> {
    /// The object thrown (in device A's cup, on device B's rail).
    pub object: ObjectParams,
    /// The acceleration endpoint, where the object's centre leaves the device (device A's
    /// cup centre at the nominal release, the end of device B's rail), m.
    pub release_point_m: [f64; 3],
    /// When the device is triggered (A's latch lets the arm go, B's solenoid current is
    /// cut), s.
    pub trigger_time_s: f64,
    /// Gravity (along -Z), m/s^2.
    pub gravity_m_s2: f64,
    /// The device: geometry, spring and scatter.
    pub device: D,
}

impl<D: Default> Default for Throwing<D> {
    /// The tennis ball released 1 m above the origin at t = 0 by the device's defaults.
    fn default() -> Self {
        Self {
            object: ObjectParams::tennis_ball(),
            release_point_m: [0.0, 0.0, 1.0],
            trigger_time_s: 0.0,
            gravity_m_s2: 9.81,
            device: D::default(),
        }
    }
}
