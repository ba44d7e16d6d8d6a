//! The mission state machine of the paper (section 4), pure: events in, actions out.
//!
//! "Initial state: robot waits for a good fix on its position, then Wait. Wait state:
//! robot waits for a goal. Scan state: the robot spins until it faces the goal, scans the
//! environment by tilting the laser, builds the costmap and plans; then Follow. Follow
//! state: the robot follows the plan; if it travels more than 2 m it transitions to the
//! Scan state; once the goal is reached, Wait. The robot transitions to the Scan state as
//! soon as it has received a user defined goal point irrespective of its current state
//! (except the Initial state). In case of a timeout in the Scan or Follow states, the
//! robot transitions to the Wait state."
//!
//! Forward, Turn and BackUp are simple commanded states (an operator's, or recovery's:
//! when stuck or blocked the robot backs up and scans again, and after
//! `max_recoveries` tries it gives the goal up and waits, saying why). Operator goals
//! outrank classifier goals (a pre-empted classifier goal waits in the queue; a newer
//! operator goal replaces an older one). Every transition is logged with its time and reason; an
//! event the current state cannot take is an error and changes nothing.

use thiserror::Error;

pub mod config;
pub use config::NavigatorConfig;

/// Who sent a goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum GoalSource {
    Classifier,
    Operator,
}

/// A goal position [m] in the map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalRequest {
    pub id: u64,
    pub x: f64,
    pub y: f64,
    pub source: GoalSource,
    /// The recoveries this goal is worth (the config's `max_recoveries` when `None`): a
    /// place to look from is one of many, a rock or an operator's goal is not.
    pub max_recoveries: Option<u32>,
}

/// Where Scan is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScanPhase {
    /// Spinning to face the goal.
    Facing,
    /// Tilting the LIDAR through a sweep.
    Sweeping,
    /// Building the costmap and planning.
    Planning,
}

/// The machine's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum State {
    Initial,
    Wait,
    Scan(ScanPhase),
    Follow,
    Forward,
    Turn,
    BackUp,
}

impl State {
    /// The state's name without its phase.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Initial => "Initial",
            Self::Wait => "Wait",
            Self::Scan(_) => "Scan",
            Self::Follow => "Follow",
            Self::Forward => "Forward",
            Self::Turn => "Turn",
            Self::BackUp => "BackUp",
        }
    }
}

/// What happened.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// Time passes; the current pose (x, y [m], heading [rad]).
    Tick {
        t_s: f64,
        x: f64,
        y: f64,
        heading: f64,
    },
    /// The localization has a good pose (its calibration drive is done).
    PoseReady,
    /// A new goal.
    Goal(GoalRequest),
    /// Scan: the robot faces the goal.
    Faced,
    /// Scan: the tilt sweep is in the map.
    SweepDone,
    /// Scan: A* found a path (its length [m]).
    Planned {
        length_m: f64,
    },
    /// Scan: no path (the goal stays unreachable from here).
    PlanFailed {
        reason: String,
    },
    /// Follow: the controller found no valid trajectory.
    Blocked {
        reason: String,
    },
    /// Follow: within the goal tolerance.
    GoalReached,
    /// An operator's simple commands.
    OperatorForward {
        distance_m: f64,
    },
    OperatorTurn {
        angle_rad: f64,
    },
    OperatorBackUp {
        distance_m: f64,
    },
    /// The navigator's own short move straight ahead, and why (closer to a rock the arm
    /// missed): Forward, the current goal kept, as an operator's move.
    Nudge {
        distance_m: f64,
        reason: String,
    },
    /// The navigator withdraws its own current goal (Scan or Follow) for a better one,
    /// and why (a rock seen on the way to a place to explore from): given up as
    /// replaced, not as failed. An operator's goal is not the navigator's to withdraw.
    Withdraw {
        reason: String,
    },
    /// Forward, Turn or BackUp is done.
    MotionDone,
    /// The operator cancels the current goal.
    Cancel,
}

/// What the robot should do.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Stop,
    FaceGoal {
        x: f64,
        y: f64,
    },
    Sweep,
    Plan {
        x: f64,
        y: f64,
    },
    FollowPlan,
    Forward {
        distance_m: f64,
    },
    Turn {
        angle_rad: f64,
    },
    BackUp {
        distance_m: f64,
        /// A recovery's: back along the way the robot came (the ground it drove is
        /// known), not straight back blind. An operator's backs up straight.
        retrace: bool,
    },
    /// The goal is reached (collect it, score it).
    GoalDone {
        id: u64,
    },
    /// The goal is given up, and why.
    GoalAbandoned {
        id: u64,
        reason: String,
    },
}

/// One logged transition.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    pub t_s: f64,
    pub from: State,
    pub to: State,
    pub reason: String,
}

/// An event the current state cannot take.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{event} is not possible in {state}")]
pub struct MissionError {
    pub state: &'static str,
    pub event: String,
}

pub struct Mission {
    pub config: NavigatorConfig,
    state: State,
    goal: Option<GoalRequest>,
    queue: Vec<GoalRequest>,
    log: Vec<Transition>,
    t_s: f64,
    entered_s: f64,
    pose: Option<(f64, f64)>,
    /// Travel since the last Scan [m].
    travelled_m: f64,
    /// (time, travelled) samples in Follow, for the stuck check.
    progress: Vec<(f64, f64)>,
    recoveries: u32,
    recovering: bool,
    /// Time spent in each state [s].
    time_in: std::collections::BTreeMap<&'static str, f64>,
}

impl Mission {
    pub fn new(config: NavigatorConfig) -> Self {
        Self {
            config,
            state: State::Initial,
            goal: None,
            queue: Vec::new(),
            log: Vec::new(),
            t_s: 0.0,
            entered_s: 0.0,
            pose: None,
            travelled_m: 0.0,
            progress: Vec::new(),
            recoveries: 0,
            recovering: false,
            time_in: Default::default(),
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn goal(&self) -> Option<GoalRequest> {
        self.goal
    }

    /// Goals waiting, best first.
    pub fn queued(&self) -> &[GoalRequest] {
        &self.queue
    }

    pub fn log(&self) -> &[Transition] {
        &self.log
    }

    /// Seconds spent in each state so far.
    pub fn time_in_states(&self) -> &std::collections::BTreeMap<&'static str, f64> {
        &self.time_in
    }

    fn go(&mut self, to: State, reason: impl Into<String>) {
        let from = self.state;
        self.log.push(Transition { t_s: self.t_s, from, to, reason: reason.into() });
        self.state = to;
        self.entered_s = self.t_s;
        if matches!(to, State::Scan(ScanPhase::Facing)) {
            self.travelled_m = 0.0;
        }
        if to == State::Follow {
            self.progress.clear();
        }
    }

    fn reject(&self, event: &Event) -> MissionError {
        MissionError { state: self.state.name(), event: format!("{event:?}") }
    }

    /// Queues a goal, operator goals ahead of classifier goals (first come first within
    /// a source).
    fn enqueue(&mut self, goal: GoalRequest) {
        let at = self.queue.iter().position(|g| g.source < goal.source).unwrap_or(self.queue.len());
        self.queue.insert(at, goal);
    }

    fn start_goal(&mut self, goal: GoalRequest, reason: String, actions: &mut Vec<Action>) {
        self.goal = Some(goal);
        self.recoveries = 0;
        self.recovering = false;
        self.go(State::Scan(ScanPhase::Facing), reason);
        actions.push(Action::FaceGoal { x: goal.x, y: goal.y });
    }

    /// To Wait, taking the next queued goal at once if there is one.
    fn enter_wait(&mut self, reason: String, actions: &mut Vec<Action>) {
        self.goal = None;
        self.go(State::Wait, reason);
        actions.push(Action::Stop);
        if !self.queue.is_empty() {
            let next = self.queue.remove(0);
            self.start_goal(next, format!("next goal {} ({:?})", next.id, next.source), actions);
        }
    }

    fn abandon(&mut self, reason: String, actions: &mut Vec<Action>) {
        if let Some(g) = self.goal {
            actions.push(Action::GoalAbandoned { id: g.id, reason: reason.clone() });
        }
        self.enter_wait(reason, actions);
    }

    fn recover(&mut self, why: String, actions: &mut Vec<Action>) {
        let limit = self.goal.and_then(|g| g.max_recoveries).unwrap_or(self.config.max_recoveries);
        if self.recoveries >= limit {
            let reason = format!("{why}; gave up after {} recoveries", self.recoveries);
            self.abandon(reason, actions);
            return;
        }
        self.recoveries += 1;
        self.recovering = true;
        self.go(State::BackUp, format!("{why}: backing up (recovery {})", self.recoveries));
        actions.push(Action::BackUp { distance_m: self.config.backup_distance_m, retrace: true });
    }

    /// Takes one event; returns what to do.
    ///
    /// # Errors
    /// [`MissionError`] for an event the current state cannot take (nothing changes).
    pub fn handle(&mut self, event: Event) -> Result<Vec<Action>, MissionError> {
        let mut actions = Vec::new();
        let c = self.config.clone();
        match (&event, self.state) {
            (Event::Tick { t_s, x, y, .. }, state) => {
                let dt = (t_s - self.t_s).max(0.0);
                *self.time_in.entry(state.name()).or_insert(0.0) += dt;
                self.t_s = *t_s;
                if let Some((px, py)) = self.pose {
                    self.travelled_m += (x - px).hypot(y - py);
                }
                self.pose = Some((*x, *y));
                let age = self.t_s - self.entered_s;
                match state {
                    State::Scan(_) if age > c.scan_timeout_s => {
                        self.abandon(format!("Scan timed out after {age:.0} s"), &mut actions);
                    }
                    State::Follow if age > c.follow_timeout_s => {
                        self.abandon(format!("Follow timed out after {age:.0} s"), &mut actions);
                    }
                    // Mapping on the move, Follow sweeps all the while: no stop to rescan.
                    State::Follow if !c.map_while_following && self.travelled_m > c.rescan_distance_m => {
                        let reason = format!("travelled {:.1} m since the last scan", self.travelled_m);
                        let g = self.goal.expect("Follow has a goal");
                        self.go(State::Scan(ScanPhase::Facing), reason);
                        actions.push(Action::FaceGoal { x: g.x, y: g.y });
                    }
                    State::Follow => {
                        self.progress.push((self.t_s, self.travelled_m));
                        let window = c.stuck_window_s;
                        self.progress.retain(|(t, _)| self.t_s - t <= window + 1e-9);
                        let (t0, d0) = self.progress[0];
                        if self.t_s - t0 >= window - 1e-9 && self.travelled_m - d0 < c.stuck_progress_m {
                            let why = format!("stuck: {:.2} m in {window:.0} s", self.travelled_m - d0);
                            self.recover(why, &mut actions);
                        }
                    }
                    _ => {}
                }
            }
            (Event::PoseReady, State::Initial) => {
                self.enter_wait("the localization has a good pose".into(), &mut actions);
            }
            (Event::Goal(goal), State::Initial) => {
                self.enqueue(*goal);
            }
            (Event::Goal(goal), _) if goal.source == GoalSource::Operator => {
                match self.goal {
                    // Pre-empted, not lost: it waits behind the operator's goals.
                    Some(current) if current.source == GoalSource::Classifier => self.enqueue(current),
                    // The operator changed their mind: the newest operator goal wins.
                    Some(current) => actions.push(Action::GoalAbandoned {
                        id: current.id,
                        reason: format!("replaced by operator goal {}", goal.id),
                    }),
                    None => {}
                }
                self.start_goal(
                    *goal,
                    format!("operator goal {} at ({:.1}, {:.1})", goal.id, goal.x, goal.y),
                    &mut actions,
                );
            }
            (Event::Goal(goal), State::Wait) => {
                self.start_goal(
                    *goal,
                    format!("classifier goal {} at ({:.1}, {:.1})", goal.id, goal.x, goal.y),
                    &mut actions,
                );
            }
            (Event::Goal(goal), _) => self.enqueue(*goal),
            (Event::Faced, State::Scan(ScanPhase::Facing)) => {
                self.go(State::Scan(ScanPhase::Sweeping), "facing the goal");
                actions.push(Action::Sweep);
            }
            (Event::SweepDone, State::Scan(ScanPhase::Sweeping)) => {
                let g = self.goal.expect("Scan has a goal");
                self.go(State::Scan(ScanPhase::Planning), "sweep in the map");
                actions.push(Action::Plan { x: g.x, y: g.y });
            }
            (Event::Planned { length_m }, State::Scan(ScanPhase::Planning)) => {
                self.go(State::Follow, format!("planned {length_m:.1} m"));
                actions.push(Action::FollowPlan);
            }
            (Event::PlanFailed { reason }, State::Scan(ScanPhase::Planning)) => {
                let why = format!("no plan: {reason}");
                if self.recovering {
                    self.recover(why, &mut actions);
                } else {
                    self.abandon(why, &mut actions);
                }
            }
            (Event::Blocked { reason }, State::Follow) => self.recover(format!("blocked: {reason}"), &mut actions),
            (Event::GoalReached, State::Follow) => {
                let g = self.goal.expect("Follow has a goal");
                actions.push(Action::GoalDone { id: g.id });
                self.recovering = false;
                self.enter_wait(format!("goal {} reached", g.id), &mut actions);
            }
            (Event::OperatorForward { distance_m }, s) if s != State::Initial => {
                self.go(State::Forward, format!("operator: forward {distance_m:.1} m"));
                self.recovering = false;
                actions.push(Action::Forward { distance_m: *distance_m });
            }
            (Event::Nudge { distance_m, reason }, s) if s != State::Initial => {
                self.go(State::Forward, format!("{reason}: forward {distance_m:.1} m"));
                self.recovering = false;
                actions.push(Action::Forward { distance_m: *distance_m });
            }
            (Event::OperatorTurn { angle_rad }, s) if s != State::Initial => {
                self.go(State::Turn, format!("operator: turn {angle_rad:.2} rad"));
                self.recovering = false;
                actions.push(Action::Turn { angle_rad: *angle_rad });
            }
            (Event::OperatorBackUp { distance_m }, s) if s != State::Initial => {
                self.go(State::BackUp, format!("operator: back up {distance_m:.1} m"));
                self.recovering = false;
                actions.push(Action::BackUp { distance_m: *distance_m, retrace: false });
            }
            (Event::MotionDone, State::BackUp) if self.recovering => {
                let g = self.goal.expect("a recovery has a goal");
                self.go(State::Scan(ScanPhase::Facing), "backed up: scanning again");
                actions.push(Action::FaceGoal { x: g.x, y: g.y });
            }
            (Event::MotionDone, State::Forward | State::Turn | State::BackUp) => {
                match self.goal {
                    // An operator's motion during a goal: resume it with a fresh scan.
                    Some(g) => {
                        self.go(State::Scan(ScanPhase::Facing), "motion done: resuming the goal");
                        actions.push(Action::FaceGoal { x: g.x, y: g.y });
                    }
                    None => self.enter_wait("motion done".into(), &mut actions),
                }
            }
            (Event::Withdraw { reason }, State::Scan(_) | State::Follow)
                if self.goal.is_some_and(|g| g.source == GoalSource::Classifier) =>
            {
                self.recovering = false;
                self.abandon(format!("replaced: {reason}"), &mut actions);
            }
            (Event::Cancel, s) if s != State::Initial => self.abandon("cancelled by the operator".into(), &mut actions),
            _ => return Err(self.reject(&event)),
        }
        Ok(actions)
    }
}
