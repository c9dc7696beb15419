//! The studio's mouse handling as a plain state machine, as MuJoCo's `simulate` maps it: a
//! double click (left button, < 0.3 s apart, within a few pixels) selects what is under the
//! cursor; Ctrl + right drag pulls the selection with the perturbation spring (Ctrl + left drag
//! turns it), other drags move the camera (left orbits, right pans; Shift for the horizontal
//! variants), the wheel zooms. No window or OpenGL here: events in, [`Gesture`]s out, so the
//! rules are unit-tested.

/// Longest time between the two clicks of a double click, s (MuJoCo's `simulate` uses 0.3 s).
pub const DOUBLE_CLICK_S: f64 = 0.3;

/// Farthest the cursor may move between the two clicks of a double click, pixels.
pub const DOUBLE_CLICK_PX: f64 = 6.0;

/// A mouse button.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Button {
    /// The left button.
    Left,
    /// The right button.
    Right,
    /// The middle button (the wheel).
    Middle,
}

/// The modifier keys held with a mouse event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Mods {
    /// Control.
    pub ctrl: bool,
    /// Shift.
    pub shift: bool,
}

/// What a mouse drag does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drag {
    /// Orbit the camera; `horizontal` with Shift.
    Orbit {
        /// MuJoCo's ROTATE_H instead of ROTATE_V.
        horizontal: bool,
    },
    /// Pan the camera.
    Pan {
        /// MuJoCo's MOVE_H instead of MOVE_V.
        horizontal: bool,
    },
    /// Zoom the camera (middle button).
    Zoom,
    /// Pull the selection in translation.
    Pull {
        /// In the horizontal plane (Shift) instead of the vertical one facing the camera.
        horizontal: bool,
    },
    /// Turn the selection.
    Turn,
}

/// What the input means for the studio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gesture {
    /// Select what is under (x, y) (window pixels from the top left).
    Select {
        /// Column.
        x: f64,
        /// Row.
        y: f64,
    },
    /// A drag started at (x, y).
    Begin {
        /// What it does.
        drag: Drag,
        /// Column.
        x: f64,
        /// Row.
        y: f64,
    },
    /// The drag moved by (dx, dy) pixels.
    Move {
        /// What it does.
        drag: Drag,
        /// Columns, right positive.
        dx: f64,
        /// Rows, down positive.
        dy: f64,
    },
    /// The drag ended.
    End {
        /// What it did.
        drag: Drag,
    },
    /// The wheel turned (positive: away from the user).
    Scroll {
        /// Wheel steps.
        dy: f64,
    },
}

/// The mouse's state between events.
#[derive(Debug, Clone, Default)]
pub struct Mouse {
    cursor: (f64, f64),
    drag: Option<(Button, Drag)>,
    last_click: Option<(f64, (f64, f64))>,
}

impl Mouse {
    /// A mouse at the top-left corner with no button down.
    pub fn new() -> Mouse {
        Mouse::default()
    }

    /// A button went down at time `t` (s, the event's time stamp).
    pub fn press(&mut self, t: f64, button: Button, mods: Mods) -> Vec<Gesture> {
        let (x, y) = self.cursor;
        let mut out = Vec::new();
        if button == Button::Left && !mods.ctrl {
            let double = self.last_click.is_some_and(|(t0, (x0, y0))| {
                t - t0 <= DOUBLE_CLICK_S && (x - x0).hypot(y - y0) <= DOUBLE_CLICK_PX
            });
            if double {
                self.last_click = None;
                out.push(Gesture::Select { x, y });
            } else {
                self.last_click = Some((t, (x, y)));
            }
        }
        if self.drag.is_none() {
            let drag = match (button, mods.ctrl) {
                (Button::Right, true) => Drag::Pull {
                    horizontal: mods.shift,
                },
                (Button::Left, true) => Drag::Turn,
                (Button::Left, false) => Drag::Orbit {
                    horizontal: mods.shift,
                },
                (Button::Right, false) => Drag::Pan {
                    horizontal: mods.shift,
                },
                (Button::Middle, _) => Drag::Zoom,
            };
            self.drag = Some((button, drag));
            out.push(Gesture::Begin { drag, x, y });
        }
        out
    }

    /// A button went up.
    pub fn release(&mut self, button: Button) -> Vec<Gesture> {
        match self.drag {
            Some((b, drag)) if b == button => {
                self.drag = None;
                vec![Gesture::End { drag }]
            }
            _ => Vec::new(),
        }
    }

    /// The cursor moved to (x, y).
    pub fn moved(&mut self, x: f64, y: f64) -> Vec<Gesture> {
        let (dx, dy) = (x - self.cursor.0, y - self.cursor.1);
        self.cursor = (x, y);
        match self.drag {
            Some((_, drag)) if dx != 0.0 || dy != 0.0 => vec![Gesture::Move { drag, dx, dy }],
            _ => Vec::new(),
        }
    }

    /// The wheel turned.
    pub fn scrolled(&mut self, dy: f64) -> Vec<Gesture> {
        vec![Gesture::Scroll { dy }]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NONE: Mods = Mods {
        ctrl: false,
        shift: false,
    };
    const CTRL: Mods = Mods {
        ctrl: true,
        shift: false,
    };

    #[test]
    fn two_quick_clicks_in_place_select_and_slow_or_far_ones_do_not() {
        let mut m = Mouse::new();
        m.moved(100.0, 50.0);
        m.press(1.0, Button::Left, NONE);
        m.release(Button::Left);
        // Both clicks may arrive in one slow frame: only their time stamps count.
        let g = m.press(1.25, Button::Left, NONE);
        assert_eq!(g[0], Gesture::Select { x: 100.0, y: 50.0 });
        m.release(Button::Left);
        // A third click right after is the first of a new pair.
        let g = m.press(1.3, Button::Left, NONE);
        assert!(!g.iter().any(|g| matches!(g, Gesture::Select { .. })));
        m.release(Button::Left);
        // Too slow.
        let g = m.press(1.3 + DOUBLE_CLICK_S + 0.01, Button::Left, NONE);
        assert!(!g.iter().any(|g| matches!(g, Gesture::Select { .. })));
        m.release(Button::Left);
        // Too far apart.
        m.moved(120.0, 50.0);
        let g = m.press(1.7, Button::Left, NONE);
        assert!(!g.iter().any(|g| matches!(g, Gesture::Select { .. })));
    }

    #[test]
    fn ctrl_right_drag_pulls_and_plain_drags_move_the_camera() {
        let mut m = Mouse::new();
        m.moved(10.0, 10.0);
        let g = m.press(0.0, Button::Right, CTRL);
        let pull = Drag::Pull { horizontal: false };
        assert_eq!(
            g,
            vec![Gesture::Begin {
                drag: pull,
                x: 10.0,
                y: 10.0
            }]
        );
        assert_eq!(
            m.moved(10.0, 0.0),
            vec![Gesture::Move {
                drag: pull,
                dx: 0.0,
                dy: -10.0
            }]
        );
        // Another button during the drag changes nothing; the drag's own button ends it.
        assert!(m.press(0.1, Button::Left, NONE).is_empty());
        assert!(m.release(Button::Left).is_empty());
        assert_eq!(m.release(Button::Right), vec![Gesture::End { drag: pull }]);
        assert!(m.moved(0.0, 0.0).is_empty());
        let g = m.press(1.0, Button::Left, NONE);
        assert!(matches!(
            g[..],
            [Gesture::Begin {
                drag: Drag::Orbit { horizontal: false },
                ..
            }]
        ));
        m.release(Button::Left);
        let g = m.press(
            2.0,
            Button::Right,
            Mods {
                ctrl: false,
                shift: true,
            },
        );
        assert!(matches!(
            g[..],
            [Gesture::Begin {
                drag: Drag::Pan { horizontal: true },
                ..
            }]
        ));
    }
}
