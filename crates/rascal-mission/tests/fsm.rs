//! Every transition of the paper's state machine, each with its trigger.

use rascal_mission::{Action, Event, GoalRequest, GoalSource, Mission, NavigatorConfig, ScanPhase, State};

fn goal(id: u64, source: GoalSource) -> GoalRequest {
    GoalRequest { id, x: 5.0, y: id as f64, source, max_recoveries: None }
}

fn tick(t_s: f64, x: f64) -> Event {
    Event::Tick { t_s, x, y: 0.0, heading: 0.0 }
}

/// A mission in Wait at t = 0.
fn waiting() -> Mission {
    waiting_with(NavigatorConfig::default())
}

fn waiting_with(config: NavigatorConfig) -> Mission {
    let mut m = Mission::new(config);
    m.handle(tick(0.0, 0.0)).unwrap();
    m.handle(Event::PoseReady).unwrap();
    m
}

/// Through Scan into Follow for the current goal.
fn scan_to_follow(m: &mut Mission) {
    assert_eq!(m.handle(Event::Faced).unwrap(), vec![Action::Sweep]);
    assert!(matches!(m.handle(Event::SweepDone).unwrap()[..], [Action::Plan { .. }]));
    assert_eq!(m.handle(Event::Planned { length_m: 5.0 }).unwrap(), vec![Action::FollowPlan]);
    assert_eq!(m.state(), State::Follow);
}

#[test]
fn initial_waits_for_a_good_pose_and_keeps_goals_for_later() {
    let mut m = Mission::new(NavigatorConfig::default());
    assert_eq!(m.state(), State::Initial);
    // A goal does not pre-empt Initial: it is kept.
    assert!(m.handle(Event::Goal(goal(1, GoalSource::Operator))).unwrap().is_empty());
    assert_eq!(m.state(), State::Initial);
    assert!(m.handle(Event::OperatorForward { distance_m: 1.0 }).is_err());
    let actions = m.handle(Event::PoseReady).unwrap();
    assert_eq!(actions, vec![Action::Stop, Action::FaceGoal { x: 5.0, y: 1.0 }]);
    assert_eq!(m.state(), State::Scan(ScanPhase::Facing));
    let names: Vec<_> = m.log().iter().map(|t| (t.from.name(), t.to.name())).collect();
    assert_eq!(names, vec![("Initial", "Wait"), ("Wait", "Scan")]);
}

#[test]
fn a_goal_is_scanned_planned_followed_and_reached() {
    let mut m = waiting();
    assert_eq!(
        m.handle(Event::Goal(goal(7, GoalSource::Classifier))).unwrap(),
        vec![Action::FaceGoal { x: 5.0, y: 7.0 }]
    );
    scan_to_follow(&mut m);
    let actions = m.handle(Event::GoalReached).unwrap();
    assert_eq!(actions, vec![Action::GoalDone { id: 7 }, Action::Stop]);
    assert_eq!(m.state(), State::Wait);
    assert!(m.log().iter().all(|t| !t.reason.is_empty()));
}

#[test]
fn an_operator_goal_preempts_scan_and_follow_and_outranks_the_classifier() {
    let mut m = waiting();
    m.handle(Event::Goal(goal(1, GoalSource::Classifier))).unwrap();
    // In Scan: an operator goal takes over; the classifier's waits.
    m.handle(Event::Goal(goal(2, GoalSource::Operator))).unwrap();
    assert_eq!((m.state(), m.goal().unwrap().id), (State::Scan(ScanPhase::Facing), 2));
    assert_eq!(m.queued().iter().map(|g| g.id).collect::<Vec<_>>(), vec![1]);
    scan_to_follow(&mut m);
    // In Follow: a classifier goal queues behind; an operator goal pre-empts and queues
    // ahead of every classifier goal.
    m.handle(Event::Goal(goal(3, GoalSource::Classifier))).unwrap();
    assert_eq!(m.state(), State::Follow);
    m.handle(Event::Goal(goal(4, GoalSource::Operator))).unwrap();
    assert_eq!((m.state(), m.goal().unwrap().id), (State::Scan(ScanPhase::Facing), 4));
    // A newer operator goal replaces an older one.
    let actions = m.handle(Event::Goal(goal(5, GoalSource::Operator))).unwrap();
    assert!(matches!(&actions[0], Action::GoalAbandoned { id: 4, reason } if reason.contains("replaced")));
    scan_to_follow(&mut m);
    m.handle(Event::GoalReached).unwrap();
    // Then the classifier's, first come first.
    assert_eq!(m.goal().unwrap().id, 1);
    assert_eq!(m.queued().iter().map(|g| g.id).collect::<Vec<_>>(), vec![3]);
}

#[test]
fn follow_scans_again_after_two_metres() {
    // The paper's stop-and-scan loop (without mapping on the move).
    let mut m = waiting_with(NavigatorConfig { map_while_following: false, ..NavigatorConfig::default() });
    m.handle(Event::Goal(goal(1, GoalSource::Operator))).unwrap();
    scan_to_follow(&mut m);
    for k in 1..=20 {
        m.handle(tick(k as f64 * 0.25, k as f64 * 0.1)).unwrap();
    }
    assert_eq!(m.state(), State::Follow, "2.0 m is not more than 2 m");
    let actions = m.handle(tick(5.25, 2.1)).unwrap();
    assert_eq!(m.state(), State::Scan(ScanPhase::Facing));
    assert_eq!(actions, vec![Action::FaceGoal { x: 5.0, y: 1.0 }]);
    assert!(m.log().last().unwrap().reason.contains("travelled 2.1 m"));
}

#[test]
fn mapping_on_the_move_follow_does_not_rescan_by_distance() {
    let mut m = waiting();
    m.handle(Event::Goal(goal(1, GoalSource::Operator))).unwrap();
    scan_to_follow(&mut m);
    for k in 1..=100 {
        assert!(m.handle(tick(k as f64 * 0.25, k as f64 * 0.1)).unwrap().is_empty());
    }
    assert_eq!(m.state(), State::Follow, "10 m driven, sweeping all the while");
}

#[test]
fn timeouts_in_scan_and_follow_end_in_wait() {
    let config = NavigatorConfig { scan_timeout_s: 30.0, follow_timeout_s: 40.0, ..NavigatorConfig::default() };
    let mut m = Mission::new(config);
    m.handle(Event::PoseReady).unwrap();
    m.handle(Event::Goal(goal(1, GoalSource::Operator))).unwrap();
    m.handle(tick(29.0, 0.0)).unwrap();
    assert_eq!(m.state().name(), "Scan");
    let actions = m.handle(tick(31.0, 0.0)).unwrap();
    assert_eq!(m.state(), State::Wait);
    assert!(matches!(&actions[0], Action::GoalAbandoned { id: 1, reason } if reason.contains("Scan timed out")));
    // Follow: moving slowly (never stuck, never 2 m) until its timeout.
    m.handle(Event::Goal(goal(2, GoalSource::Operator))).unwrap();
    scan_to_follow(&mut m);
    let mut t = 31.0;
    while m.state() == State::Follow {
        t += 0.5;
        m.handle(tick(t, (t - 31.0) * 0.03)).unwrap();
        assert!(t < 80.0);
    }
    assert_eq!(m.state(), State::Wait);
    assert!(
        m.log().last().unwrap().reason.contains("Follow timed out")
            || m.log()[m.log().len() - 2].reason.contains("Follow timed out")
    );
}

#[test]
fn blocked_or_stuck_backs_up_rescans_and_after_n_tries_waits_with_the_reason() {
    let mut m = waiting();
    m.handle(Event::Goal(goal(1, GoalSource::Operator))).unwrap();
    scan_to_follow(&mut m);
    for attempt in 1..=3 {
        let actions = m.handle(Event::Blocked { reason: "rock ahead".into() }).unwrap();
        assert_eq!(actions, vec![Action::BackUp { distance_m: 0.6, retrace: true }], "attempt {attempt}");
        assert_eq!(m.state(), State::BackUp);
        assert_eq!(m.handle(Event::MotionDone).unwrap(), vec![Action::FaceGoal { x: 5.0, y: 1.0 }]);
        scan_to_follow(&mut m);
    }
    let actions = m.handle(Event::Blocked { reason: "rock ahead".into() }).unwrap();
    assert_eq!(m.state(), State::Wait);
    assert!(
        matches!(&actions[0], Action::GoalAbandoned { reason, .. } if reason.contains("gave up after 3 recoveries"))
    );
    // Stuck: no progress over the window in Follow.
    m.handle(Event::Goal(goal(2, GoalSource::Operator))).unwrap();
    scan_to_follow(&mut m);
    for k in 1..=17 {
        m.handle(tick(100.0 + k as f64 * 0.5, 0.0)).unwrap();
        if m.state() != State::Follow {
            break;
        }
    }
    assert_eq!(m.state(), State::BackUp);
    assert!(m.log().last().unwrap().reason.starts_with("stuck"));
}

#[test]
fn a_goal_worth_fewer_recoveries_is_given_up_sooner() {
    let mut m = waiting();
    let view = GoalRequest { max_recoveries: Some(1), ..goal(1, GoalSource::Classifier) };
    m.handle(Event::Goal(view)).unwrap();
    scan_to_follow(&mut m);
    let actions = m.handle(Event::Blocked { reason: "rock ahead".into() }).unwrap();
    assert_eq!(actions, vec![Action::BackUp { distance_m: 0.6, retrace: true }]);
    m.handle(Event::MotionDone).unwrap();
    scan_to_follow(&mut m);
    let actions = m.handle(Event::Blocked { reason: "rock ahead".into() }).unwrap();
    assert_eq!(m.state(), State::Wait);
    assert!(
        matches!(&actions[0], Action::GoalAbandoned { reason, .. } if reason.contains("gave up after 1 recoveries"))
    );
    // None: the config's three.
    m.handle(Event::Goal(goal(2, GoalSource::Classifier))).unwrap();
    scan_to_follow(&mut m);
    for _ in 0..3 {
        m.handle(Event::Blocked { reason: "rock ahead".into() }).unwrap();
        assert_eq!(m.state(), State::BackUp);
        m.handle(Event::MotionDone).unwrap();
        scan_to_follow(&mut m);
    }
}

#[test]
fn simple_commanded_states_and_impossible_transitions() {
    let mut m = waiting();
    assert_eq!(m.handle(Event::OperatorTurn { angle_rad: 1.0 }).unwrap(), vec![Action::Turn { angle_rad: 1.0 }]);
    assert_eq!(m.state(), State::Turn);
    m.handle(Event::MotionDone).unwrap();
    assert_eq!(m.state(), State::Wait);
    m.handle(Event::OperatorForward { distance_m: 2.0 }).unwrap();
    assert_eq!(m.state(), State::Forward);
    m.handle(Event::MotionDone).unwrap();
    // Impossible: the state does not change and the error names both.
    for event in [Event::Faced, Event::SweepDone, Event::GoalReached, Event::MotionDone, Event::PoseReady] {
        let err = m.handle(event).unwrap_err();
        assert_eq!(err.state, "Wait");
        assert_eq!(m.state(), State::Wait);
    }
    m.handle(Event::Goal(goal(1, GoalSource::Operator))).unwrap();
    assert!(m.handle(Event::GoalReached).unwrap_err().to_string().contains("not possible in Scan"));
    // An operator's motion during a goal resumes the goal with a fresh scan.
    // (straight back: an operator's back up is not a recovery's retrace)
    let backing = m.handle(Event::OperatorBackUp { distance_m: 0.5 }).unwrap();
    assert!(backing.contains(&Action::BackUp { distance_m: 0.5, retrace: false }), "{backing:?}");
    assert_eq!(m.handle(Event::MotionDone).unwrap(), vec![Action::FaceGoal { x: 5.0, y: 1.0 }]);
    m.handle(Event::Cancel).unwrap();
    assert_eq!((m.state(), m.goal()), (State::Wait, None));
    m.handle(tick(3.0, 0.0)).unwrap();
    assert_eq!(m.time_in_states().get("Wait"), Some(&3.0));
}

#[test]
fn a_nudge_moves_ahead_and_resumes_the_goal_or_waits() {
    let mut m = waiting();
    let nudge = || Event::Nudge { distance_m: 0.3, reason: "the arm missed".into() };
    assert_eq!(m.handle(nudge()).unwrap(), vec![Action::Forward { distance_m: 0.3 }]);
    assert_eq!(m.state(), State::Forward);
    assert!(m.log().last().unwrap().reason.starts_with("the arm missed: forward 0.3 m"));
    m.handle(Event::MotionDone).unwrap();
    assert_eq!(m.state(), State::Wait);
    // During a goal: the goal is kept, and resumed with a fresh scan.
    m.handle(Event::Goal(goal(1, GoalSource::Classifier))).unwrap();
    m.handle(nudge()).unwrap();
    assert_eq!(m.handle(Event::MotionDone).unwrap(), vec![Action::FaceGoal { x: 5.0, y: 1.0 }]);
}

#[test]
fn the_navigator_withdraws_its_own_goal_as_replaced_but_not_the_operators() {
    let mut m = waiting();
    let withdraw = || Event::Withdraw { reason: "a rock seen on the way".into() };
    // Nothing to withdraw in Wait.
    assert!(m.handle(withdraw()).is_err());
    m.handle(Event::Goal(goal(1, GoalSource::Classifier))).unwrap();
    scan_to_follow(&mut m);
    let actions = m.handle(withdraw()).unwrap();
    let reason = "replaced: a rock seen on the way".to_string();
    assert!(actions.contains(&Action::GoalAbandoned { id: 1, reason }), "{actions:?}");
    assert_eq!((m.state(), m.goal()), (State::Wait, None));
    // An operator's goal stays.
    m.handle(Event::Goal(goal(2, GoalSource::Operator))).unwrap();
    assert!(m.handle(withdraw()).is_err());
    assert_eq!(m.goal().map(|g| g.id), Some(2));
}
