//! The progressive training environment (§II-D-3): tolerances shrink and the task range S grows
//! with every completed round; shared by all parallel environments and saved in checkpoints.

use serde::{Deserialize, Serialize};

use crate::config::CurriculumConfig;

/// The curriculum's current values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curriculum {
    /// Position tolerance of "reached" (m).
    pub pos_tolerance_m: f64,
    /// Quaternion-distance tolerance of "reached".
    pub quat_tolerance: f64,
    /// Random range S of eq. 25.
    pub range: f64,
    /// Rounds completed (both arms reached) so far.
    pub rounds_completed: u64,
    schedule: CurriculumConfig,
}

impl Curriculum {
    /// The curriculum at its start values.
    pub fn new(schedule: CurriculumConfig) -> Self {
        Self {
            pos_tolerance_m: schedule.pos_tolerance_start_m,
            quat_tolerance: schedule.quat_tolerance_start,
            range: schedule.range_start,
            rounds_completed: 0,
            schedule,
        }
    }

    /// The curriculum held at its final values (evaluation: 0.01 m, 0.2; S is set by the scenario).
    pub fn final_values(schedule: CurriculumConfig) -> Self {
        Self {
            pos_tolerance_m: schedule.pos_tolerance_final_m,
            quat_tolerance: schedule.quat_tolerance_final,
            range: schedule.range_final,
            rounds_completed: 0,
            schedule,
        }
    }

    /// One completed round: tolerances ×decay down to their floors, S +step up to its ceiling.
    pub fn advance(&mut self) {
        let s = &self.schedule;
        self.pos_tolerance_m =
            (self.pos_tolerance_m * s.tolerance_decay).max(s.pos_tolerance_final_m);
        self.quat_tolerance = (self.quat_tolerance * s.tolerance_decay).max(s.quat_tolerance_final);
        self.range = (self.range + s.range_step).min(s.range_final);
        self.rounds_completed += 1;
    }

    /// Whether every value has reached its final value.
    pub fn is_final(&self) -> bool {
        let s = &self.schedule;
        self.pos_tolerance_m <= s.pos_tolerance_final_m
            && self.quat_tolerance <= s.quat_tolerance_final
            && self.range >= s.range_final
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_the_paper_schedule() {
        let mut c = Curriculum::new(CurriculumConfig::default());
        assert_eq!(
            (c.pos_tolerance_m, c.quat_tolerance, c.range),
            (0.08, 0.4, 0.5)
        );
        for n in 1..=400u64 {
            c.advance();
            let nf = n as f64;
            // Closed forms: 0.08·0.993ⁿ floored at 0.01, 0.4·0.993ⁿ floored at 0.2, 0.5 + 0.004n capped at 0.95.
            assert!((c.pos_tolerance_m - (0.08 * 0.993f64.powf(nf)).max(0.01)).abs() < 1e-12);
            assert!((c.quat_tolerance - (0.4 * 0.993f64.powf(nf)).max(0.2)).abs() < 1e-12);
            assert!((c.range - (0.5 + 0.004 * nf).min(0.95)).abs() < 1e-12);
            assert_eq!(c.rounds_completed, n);
        }
        // ln(1/8)/ln(0.993) ≈ 296 rounds to the position floor; S caps after 113 rounds.
        assert!(c.is_final());
        assert_eq!(c.pos_tolerance_m, 0.01);
        assert_eq!(c.quat_tolerance, 0.2);
        assert_eq!(c.range, 0.95);
    }

    #[test]
    fn round_trips_through_serde() {
        let mut c = Curriculum::new(CurriculumConfig::default());
        for _ in 0..37 {
            c.advance();
        }
        let text = serde_json::to_string(&c).unwrap();
        let back: Curriculum = serde_json::from_str(&text).unwrap();
        assert_eq!(back, c);
    }
}
