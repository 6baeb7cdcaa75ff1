//! The `pursuit` command's library: everything the binary does, callable from tests.

pub mod bench;
pub mod check_plant;
pub mod observe;
pub mod plot;
pub mod predict_cmd;
pub mod reproduce;
pub mod run;
pub mod scenarios;
pub mod status;
pub mod stop;
