//! The game's end-to-end tests, in one binary: the documented commands' flags, headless runs
//! (pictures, stats, scripted flights and combat), and a real window under Xvfb.
mod documented;
mod game_headless;
mod game_window;
