//! Computational delay: a command computed at tick k is applied at tick k + d.
//!
//! Issue 5's closed loop pushes every freshly computed command (an MPC plan, a leg reference) and
//! applies what comes out. With `d = 1` the plan computed from the measurement of tick k reaches
//! the legs at tick k + 1 (one period late, DESIGN §6); `d = 0` is no delay.

/// A fixed-length delay line (ring buffer). Allocates its `d` slots once in [`DelayLine::new`];
/// [`DelayLine::push`] never allocates.
#[derive(Debug, Clone)]
pub struct DelayLine<T> {
    buf: Vec<T>,
    head: usize,
}

impl<T: Clone> DelayLine<T> {
    /// A line of `delay` ticks, pre-filled with `initial` (what comes out for the first `delay` pushes).
    pub fn new(delay: usize, initial: T) -> Self {
        Self { buf: vec![initial; delay], head: 0 }
    }

    /// Delay in ticks.
    pub fn delay(&self) -> usize {
        self.buf.len()
    }

    /// Pushes the value computed now and returns the value to apply now: the one pushed `delay`
    /// ticks ago (or `value` itself when the delay is 0).
    pub fn push(&mut self, value: T) -> T {
        if self.buf.is_empty() {
            return value;
        }
        let out = core::mem::replace(&mut self.buf[self.head], value);
        self.head = (self.head + 1) % self.buf.len();
        out
    }

    /// Refills every slot with `value`.
    pub fn reset(&mut self, value: T) {
        for slot in &mut self.buf {
            *slot = value.clone();
        }
        self.head = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_by_the_configured_ticks() {
        let mut d0 = DelayLine::new(0, -1);
        assert_eq!(d0.push(5), 5);
        let mut d1 = DelayLine::new(1, -1);
        assert_eq!([d1.push(0), d1.push(1), d1.push(2)], [-1, 0, 1]);
        let mut d3 = DelayLine::new(3, -1);
        let out: Vec<i32> = (0..6).map(|k| d3.push(k)).collect();
        assert_eq!(out, [-1, -1, -1, 0, 1, 2]);
        d3.reset(9);
        assert_eq!(d3.push(0), 9);
    }
}
