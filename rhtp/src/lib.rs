//! # rhtp
//!
//! The agriculture front end of `covertour`: energy-efficient planning for
//! repetitive heterogeneous tasks (Xie, Goldberg, Song), where a mobile
//! manipulator must observe each weed close up before it flames it.
//!
//! ## Pipeline
//! 1. [`scene`]: a `.rhtp` scene file (TOML) is read and validated.
//! 2. [`ptrm`]: the probabilistic target reachability map `p_i(x_b)`, the
//!    probability that a base at `x_b` can flame target `i` under the
//!    truncated-normal prior of its manipulation point (eq. (8)-(9)).
//! 3. [`partition`]: the task space partition of Def. 3 on a [`raster`] (cells
//!    labelled by their parent sets as `bitvec` signatures, optionally split
//!    by level sets of `p_i`), the probability matrix `P` (eq. (10)) and the
//!    region distances `e_d`.
//! 4. [`plan`]: the `covertour` instance (a path from the start to the goal
//!    through chosen regions, stop cost 1, travel weight gamma, coverage
//!    `1 - prod_j (1 - phi_j P_ij) >= delta`), its exact solution, and the
//!    base poses: the shortest path with one pose per chosen region.
//!
//! 5. [`field`]: a field (a scene with a `[camera]`) is run as the paper's
//!    renewal process, one camera view per cycle, each planned as a scene of
//!    its own and simulated with [`simulate`]; [`view`] runs rows under
//!    cameras of several view lengths (`rhtp experiment view`).
//!
//! The crate contains no search of its own: every optimisation is
//! `covertour`'s.
//!
//! ## Example
//! ```
//! use rhtp::scene::Scene;
//! use std::path::Path;
//!
//! let text = r#"
//! name = "one weed"
//! [field]
//! min = [0.0, 0.0]
//! max = [1.0, 1.0]
//! [planning]
//! resolution = 0.02
//! [[targets]]
//! center = [0.5, 0.5]
//! radius = 0.2
//! "#;
//! let scene = Scene::from_toml(text, Path::new("one-weed.rhtp")).unwrap();
//! let plan = rhtp::plan::plan_scene(&scene, &covertour::Settings::default()).unwrap();
//! assert_eq!(plan.stops.len(), 1);
//! assert!(plan.success[0].1 >= 0.7);
//! ```
//!
//! # Reference
//! Y. Xie, K. Goldberg, D. Song, "Energy-efficient planning for repetitive
//! heterogeneous tasks" (the model, Def. 1-3 and eq. (1)-(15)).
#![deny(missing_docs)]

pub mod coverage;
pub mod deadline;
pub mod distances;
pub mod draw;
pub mod error;
pub mod experiment;
pub mod field;
pub mod geometry;
pub mod nearest;
pub mod obstacles;
pub mod partition;
pub mod plan;
pub mod ptrm;
pub mod random;
pub mod raster;
pub mod refinement;
pub mod scene;
pub mod shard;
pub mod simulate;
pub mod view;

pub use error::{FieldError, PlanError, SceneError, ShardError, ViewStudyError};
pub use geometry::Point;
pub use scene::Scene;
