//! A world of either friction kind, for what is chosen at run time (a scene's `mu`, a
//! checkpoint's flag): the hot loop stays monomorphised per kind.

use crate::engine::contact::friction::{Friction, Frictional, Frictionless};
use crate::engine::grains::Grains;
use crate::engine::world::{Dynamics, World};

/// A world of either friction kind, as read from a checkpoint or chosen from a scene.
#[derive(Clone, Debug)]
pub enum AnyWorld {
    /// A scene with `mu > 0`: tangential springs, histories and rotations.
    Frictional(World<Frictional>),
    /// A scene with `mu = 0`: normal forces only, no history, no rotation.
    Frictionless(World<Frictionless>),
}

/// Runs `$body` with `$w` bound to the concrete world inside an [`AnyWorld`] (monomorphised
/// per friction kind, no runtime flag in the hot loop).
#[macro_export]
macro_rules! with_world {
    ($any:expr, $w:ident => $body:expr) => {
        match $any {
            $crate::engine::any_world::AnyWorld::Frictional($w) => $body,
            $crate::engine::any_world::AnyWorld::Frictionless($w) => $body,
        }
    };
}

impl AnyWorld {
    /// A world at step 0 for `grains`: frictional when `mu > 0`, frictionless otherwise.
    pub fn new(grains: Grains, dynamics: Dynamics) -> AnyWorld {
        if dynamics.law.mu > 0.0 {
            AnyWorld::Frictional(World::new(grains, dynamics))
        } else {
            AnyWorld::Frictionless(World::new(grains, dynamics))
        }
    }

    /// Which parts of the physics are active.
    pub fn physics(&self) -> &'static str {
        match self {
            AnyWorld::Frictional(_) => Frictional::NAME,
            AnyWorld::Frictionless(_) => Frictionless::NAME,
        }
    }
}

/// The two friction kinds' ways into and out of an [`AnyWorld`], for code generic over the
/// kind that stores worlds of either.
pub trait WorldKind: Friction + Sized {
    /// The world, wrapped.
    fn wrap(w: World<Self>) -> AnyWorld;
    /// The world inside `w` when it is of this kind.
    fn unwrap(w: AnyWorld) -> Option<World<Self>>;
}

impl WorldKind for Frictional {
    fn wrap(w: World<Frictional>) -> AnyWorld {
        AnyWorld::Frictional(w)
    }

    fn unwrap(w: AnyWorld) -> Option<World<Frictional>> {
        match w {
            AnyWorld::Frictional(w) => Some(w),
            AnyWorld::Frictionless(_) => None,
        }
    }
}

impl WorldKind for Frictionless {
    fn wrap(w: World<Frictionless>) -> AnyWorld {
        AnyWorld::Frictionless(w)
    }

    fn unwrap(w: AnyWorld) -> Option<World<Frictionless>> {
        match w {
            AnyWorld::Frictionless(w) => Some(w),
            AnyWorld::Frictional(_) => None,
        }
    }
}
