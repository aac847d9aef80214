//! geoflow harness library.
#![warn(missing_docs)]
pub mod bench;
pub mod cache;
pub mod cip_run;
pub mod column;
pub mod column_peers;
pub mod cost;
pub mod fig3;
pub mod fig3_peers;
pub mod fig3_sweep;
pub mod metrics;
pub mod parity;
pub mod peers;
pub mod pile;
pub mod plot;
pub mod plot_column;
pub mod plot_cost;
pub mod readers;
pub mod run;
pub mod scene;
pub mod stability;
pub mod units;
pub mod verify;
pub mod vtk;
