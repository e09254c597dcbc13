//! The walkthrough headless: the stage's root and its eyes and hand spawned as the OpenXR backend
//! spawns them, the inputs written as its action handling writes them.

use std::time::Duration;

use bevy::time::TimeUpdateStrategy;
use room::collide::RoomCollider;

use super::*;

/// Half the distance between the eyes, m.
const HALF_IPD: f32 = 0.032;
/// The user's eye height over the stage's floor, m (not the photo's 1.6 m).
const STANDING: f32 = 1.7;

struct Walkthrough {
    app: App,
    root: Entity,
    eyes: [Entity; 2],
    hand: Entity,
}

/// A 4 × 3 m room, floor 1.5 m under the capture point, a user standing at the stage's middle
/// looking along −Z, the right hand forward and pointing 40° down.
fn walkthrough() -> Walkthrough {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, XrWalkPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
            100,
        )));
    let layout = room::Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(2.0, 1.5), -1.5, 1.1);
    app.insert_resource(RoomCollision(Some(
        RoomCollider::new(&layout).expect("room"),
    )));
    let world = app.world_mut();
    let eye = |x: f32| (Eye, Transform::from_xyz(x, STANDING, 0.0));
    let left = world.spawn(eye(-HALF_IPD)).id();
    let right = world.spawn(eye(HALF_IPD)).id();
    let hand = world
        .spawn((
            AimHand,
            Transform::from_xyz(0.2, 1.2, -0.2)
                .with_rotation(Quat::from_rotation_x(-40f32.to_radians())),
        ))
        .id();
    let root = world
        .spawn((StageRoot, Transform::default()))
        .add_children(&[left, right, hand])
        .id();
    app.update();
    Walkthrough {
        app,
        root,
        eyes: [left, right],
        hand,
    }
}

impl Walkthrough {
    fn send(&mut self, inputs: &[WalkInput]) {
        for input in inputs {
            self.app.world_mut().write_message(*input);
        }
        self.app.update();
    }

    fn world_of(&self, entity: Entity) -> Vec3 {
        self.app
            .world()
            .get::<GlobalTransform>(entity)
            .expect("placed")
            .translation()
    }

    /// The head in the room, between the eyes.
    fn head(&self) -> Vec3 {
        (self.world_of(self.eyes[0]) + self.world_of(self.eyes[1])) / 2.0
    }

    fn set_local(&mut self, entity: Entity, translation: Vec3) {
        self.app
            .world_mut()
            .get_mut::<Transform>(entity)
            .expect("transform")
            .translation = translation;
    }

    fn arc(&self) -> Option<Aim> {
        self.app.world().resource::<TeleportArc>().0.clone()
    }

    fn point_hand(&mut self, rotation: Quat) {
        self.app
            .world_mut()
            .get_mut::<Transform>(self.hand)
            .expect("hand")
            .rotation = rotation;
    }

    fn add_piece(&mut self, centre: Vec3, half: Vec3) {
        self.app.world_mut().spawn((
            Transform::from_translation(centre),
            FurnitureBounds {
                min: -half,
                max: half,
            },
        ));
        self.app.update();
    }
}

#[test]
fn the_eyes_stand_on_the_room_s_floor_at_true_scale() {
    let w = walkthrough();
    let (left, right) = (w.world_of(w.eyes[0]), w.world_of(w.eyes[1]));
    // The stage's floor is the room's floor: the eyes are at the user's own height above it,
    // over the capture point, as far apart as they are.
    assert!((left.y - (-1.5 + STANDING)).abs() < 1e-5, "{left}");
    assert!(((left + right) / 2.0).xz().length() < 1e-6);
    assert!((left.distance(right) - 2.0 * HALF_IPD).abs() < 1e-6);
    let root = w.app.world().get::<Transform>(w.root).expect("root");
    assert_eq!(root.translation, Vec3::new(0.0, -1.5, 0.0));
    assert_eq!(root.scale, Vec3::ONE);
}

#[test]
fn aiming_shows_the_arc_and_letting_go_teleports_onto_its_landing() {
    let mut w = walkthrough();
    w.send(&[WalkInput::Aim]);
    let arc = w.arc().expect("arc");
    let Landing::Floor(target) = arc.landing else {
        panic!("{:?}", arc.landing)
    };
    assert!(arc.points[0].distance(w.world_of(w.hand)) < 1e-5);
    assert!(target.z < -1.0, "{target}");
    w.send(&[WalkInput::Release]);
    assert_eq!(w.arc(), None);
    let head = w.head();
    assert!(
        (head.xz() - target.xz()).length() < 1e-4,
        "{head} vs {target}"
    );
    assert!(
        (head.y - (-1.5 + STANDING)).abs() < 1e-5,
        "the floor stays: {head}"
    );
}

#[test]
fn an_arc_into_a_wall_or_a_piece_does_not_move_the_user() {
    let mut w = walkthrough();
    // Pointing level: the arc meets the wall at z = −1.5 before the floor.
    w.point_hand(Quat::IDENTITY);
    let before = w.head();
    w.send(&[WalkInput::Aim]);
    let arc = w.arc().expect("arc");
    assert!(
        matches!(
            arc.landing,
            Landing::Blocked {
                by: teleport::Blocked::Wall,
                ..
            }
        ),
        "{:?}",
        arc.landing
    );
    w.send(&[WalkInput::Release]);
    assert_eq!(w.head(), before);
    // Pointing down again, onto a table.
    w.point_hand(Quat::from_rotation_x(-40f32.to_radians()));
    w.add_piece(Vec3::new(0.2, -1.1, -1.0), Vec3::new(0.5, 0.4, 0.5));
    w.send(&[WalkInput::Release]);
    assert_eq!(w.head(), before);
}

#[test]
fn a_snap_turn_keeps_the_head_and_turns_the_room_about_it() {
    let mut w = walkthrough();
    w.set_local(w.eyes[0], Vec3::new(0.5 - HALF_IPD, STANDING, 0.3));
    w.set_local(w.eyes[1], Vec3::new(0.5 + HALF_IPD, STANDING, 0.3));
    w.app.update();
    let before = w.head();
    w.send(&[WalkInput::Turn(std::f32::consts::FRAC_PI_4)]);
    assert!(w.head().distance(before) < 1e-4, "{} vs {before}", w.head());
    let yaw = w.app.world().resource::<Stage>().rig.yaw;
    assert!((yaw - std::f32::consts::FRAC_PI_4).abs() < 1e-6);
}

#[test]
fn the_thumbstick_walks_where_the_head_looks_and_stops_at_furniture() {
    let mut w = walkthrough();
    let before = w.head();
    // Full forward for 0.1 s: 14 cm towards −Z.
    w.send(&[WalkInput::Move(Vec2::Y)]);
    let moved = w.head() - before;
    let step = editor::walk::WALK_SPEED_M_S * 0.1;
    assert!(
        (moved - Vec3::new(0.0, 0.0, -step)).length() < 1e-4,
        "{moved}"
    );
    // A non-finite stick is ignored, an over-long one is full tilt.
    let at = w.head();
    w.send(&[WalkInput::Move(Vec2::NAN)]);
    assert_eq!(w.head(), at);
    // A sofa ahead: walking on for 3 s stops the body against it.
    w.add_piece(Vec3::new(0.0, -1.1, -1.0), Vec3::new(1.0, 0.4, 0.3));
    for _ in 0..30 {
        w.send(&[WalkInput::Move(Vec2::new(0.0, 5.0))]);
    }
    let head = w.head();
    assert!(
        (head.z - (-0.7 + editor::walk::BODY_HALF_WIDTH_M)).abs() < 0.02,
        "{head}"
    );
}

#[test]
fn a_real_step_into_a_wall_is_taken_back() {
    let mut w = walkthrough();
    // The user walks 3 m towards +X in the play area; the wall is 2 m away.
    for i in 1..=30 {
        let x = i as f32 * 0.1;
        w.set_local(w.eyes[0], Vec3::new(x - HALF_IPD, STANDING, 0.0));
        w.set_local(w.eyes[1], Vec3::new(x + HALF_IPD, STANDING, 0.0));
        w.app.update();
    }
    let head = w.head();
    assert!(
        (head.x - (2.0 - editor::walk::BODY_HALF_WIDTH_M)).abs() < 0.02,
        "{head}"
    );
}

#[test]
fn a_new_room_puts_the_stage_back_on_its_floor() {
    let mut w = walkthrough();
    w.send(&[WalkInput::Move(Vec2::Y)]);
    let layout = room::Layout::rect(Vec2::new(-3.0, -3.0), Vec2::new(3.0, 3.0), -1.2, 1.4);
    w.app.insert_resource(RoomCollision(Some(
        RoomCollider::new(&layout).expect("room"),
    )));
    w.app.update();
    let head = w.head();
    assert!(
        (head - Vec3::new(0.0, -1.2 + STANDING, 0.0)).length() < 1e-5,
        "{head}"
    );
    // Without eyes nothing moves and the inputs are dropped.
    for eye in w.eyes {
        w.app.world_mut().entity_mut(eye).remove::<Eye>();
    }
    let root = *w.app.world().get::<Transform>(w.root).expect("root");
    w.send(&[WalkInput::Move(Vec2::Y), WalkInput::Turn(1.0)]);
    assert_eq!(*w.app.world().get::<Transform>(w.root).expect("root"), root);
}
