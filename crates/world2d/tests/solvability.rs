//! Every Extension-of-Reach start is solvable: a scripted hook-and-pull policy, which sees the
//! true poses but acts only through the ordinary actions (Tool-Fixpoint frame, no noise),
//! brings the target into the goal from every start of a seeded sample.
//!
//! The script: hold the tool by its handle end M1 near O, turn the arm towards the target,
//! slide it out beside the target with the target beyond the hook's tip, step sideways so the
//! target sits in the hook's pocket, pull the handle back until the target is in reach, then
//! pick the target and move it into the goal.

use rand::SeedableRng;
use world2d::{
    Frame, GOAL_RADIUS, Location, RANGE_RADIUS, Scenario, Vec2, World, WorldConfig, tool_points,
};

const TARGET: usize = 1;
const M1: usize = 2;
const ROTATE: [usize; 2] = [5, 6];
/// Move actions: +axis1, −axis1, +axis2, −axis2; in the Tool-Fixpoint frame axis1 runs along
/// the arm from handle to hook, axis2 towards the hook's side.
const MOVES: [usize; 4] = [7, 8, 9, 10];

/// Distance along the arm from M1 to the hook's inner face, and the hook tip's offset.
const HOOK_FACE: f32 = 4.25;
const HOOK_TIP: f32 = 2.25;
/// Sideways offset of the target from the arm while the hook slides past it.
const LANE: f32 = HOOK_TIP + 1.2;

struct Script<'a> {
    world: &'a mut World,
    budget: usize,
    phase: &'static str,
}

impl Script<'_> {
    fn act(&mut self, action: usize) -> bool {
        assert!(
            self.budget > 0,
            "scripted policy ran out of steps in phase `{}`: target {:?}, tool {:?}, local {:?}",
            self.phase,
            self.world.target(),
            self.world.tool(),
            self.target_local()
        );
        self.budget -= 1;
        self.world.step(action).unwrap().terminated
    }

    fn arm_axes(&self) -> (Vec2, Vec2) {
        let a = Vec2::new(self.world.tool().angle.cos(), self.world.tool().angle.sin());
        (a, Vec2::new(-a.y, a.x))
    }

    /// The target in the arm's frame, relative to M1.
    fn target_local(&self) -> Vec2 {
        let (a1, a2) = self.arm_axes();
        let rel = self.world.target().position - self.world.location(Location::Tool(0));
        Vec2::new(rel.dot(a1), rel.dot(a2))
    }

    /// The move action whose direction best matches `dir`.
    fn move_towards(&mut self, dir: Vec2) -> bool {
        let (a1, a2) = self.arm_axes();
        let dirs = [a1, -a1, a2, -a2];
        let best = (0..4)
            .max_by(|&i, &j| dirs[i].dot(dir).total_cmp(&dirs[j].dot(dir)))
            .unwrap();
        self.act(MOVES[best])
    }

    fn solve(&mut self) {
        // 1. Hold a reachable tool location and bring M1 close to O, clear of the target.
        let first = (0..3u8)
            .find(|&i| self.world.selectable(Location::Tool(i)))
            .unwrap();
        self.act(M1 + usize::from(first));
        while self.world.location(Location::Tool(0)).length() > 1.2 {
            self.move_towards(-self.world.location(Location::Tool(0)));
        }
        self.act(M1);
        assert_eq!(self.world.selected(), Location::Tool(0));
        self.phase = "turn";
        // 2. Turn the arm (in 45° steps about M1, now next to O) to point at the target.
        let rel = self.world.target().position - self.world.location(Location::Tool(0));
        let bearing = rel.y.atan2(rel.x);
        let angle = self.world.tool().angle;
        let off = |k: i32| {
            let o = bearing - (angle + k as f32 * std::f32::consts::FRAC_PI_4);
            o.sin().atan2(o.cos()).abs()
        };
        let turns = (-4..4).min_by(|&i, &j| off(i).total_cmp(&off(j))).unwrap();
        for _ in 0..turns.abs() {
            self.act(ROTATE[usize::from(turns > 0)]);
        }
        self.phase = "slide out";
        // 3. Sideways into the lane just beyond the hook's tip, then out along the arm until
        //    the hook's inner face is past the target.
        while self.target_local().y < LANE - 0.5 {
            self.act(MOVES[3]);
        }
        while self.target_local().y > LANE + 0.5 {
            self.act(MOVES[2]);
        }
        while self.target_local().x > HOOK_FACE - 0.6 {
            self.act(MOVES[0]);
        }
        self.phase = "hook";
        // 4. Step towards the hook side until the target sits in the pocket.
        while self.target_local().y > HOOK_TIP - 0.3 {
            self.act(MOVES[2]);
        }
        self.phase = "pull";
        // 5. Pull the target in, with the hook (−axis1) or the arm (+axis2), whichever heads
        //    more directly to O, until the target is well inside the range.
        while self.world.target().position.length() > RANGE_RADIUS - 1.0 {
            let (a1, a2) = self.arm_axes();
            let home = -self.world.target().position;
            self.act(if a2.dot(home) > (-a1).dot(home) {
                MOVES[2]
            } else {
                MOVES[1]
            });
        }
        self.phase = "carry";
        // 6. Pick the target and carry it into the goal.
        self.act(TARGET);
        assert_eq!(self.world.selected(), Location::Target);
        while !self.move_towards(-self.world.target().position) {}
        assert!(self.world.target().position.length() <= GOAL_RADIUS);
    }
}

#[test]
fn a_scripted_hook_and_pull_policy_solves_every_sampled_start() {
    let config = WorldConfig {
        scenario: Scenario::ExtensionOfReach,
        frame: Frame::ToolFixpoint,
        action_noise: 0.0,
        max_steps: 10_000,
        ..Default::default()
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2024);
    let mut world = World::new(config, 0).unwrap();
    let mut lengths = Vec::new();
    for _ in 0..200 {
        let task = Scenario::ExtensionOfReach.sample(&mut rng);
        assert!(task.target.position.length() > RANGE_RADIUS);
        assert!(
            tool_points(&task.tool)
                .iter()
                .any(|p| p.length() <= RANGE_RADIUS)
        );
        world.reset_to(task).unwrap();
        let mut script = Script {
            world: &mut world,
            budget: 200,
            phase: "retract",
        };
        script.solve();
        lengths.push(200 - script.budget);
    }
    // The scripted solutions fit in the 100-step episodes of the thesis.
    assert!(lengths.iter().all(|&l| l <= 100), "{lengths:?}");
}
