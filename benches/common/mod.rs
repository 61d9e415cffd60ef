//! Instance loaders shared by the benches: generated instances (always
//! available) and the reference files shipped in `instances/reference`.

use std::path::Path;

use covertour::generate::{generate, GeneratedRoute, GeneratorConfig};
use covertour::{io, Instance};

/// A benchmark instance and its label, which carries the size.
pub struct Named {
    /// `"<size class> <name> (<n> nodes)"`.
    pub label: String,
    /// The instance.
    pub instance: Instance,
}

fn named(class: &str, name: &str, instance: Instance) -> Named {
    Named {
        label: format!("{class} {name} ({} nodes)", instance.node_count()),
        instance,
    }
}

/// A reference instance shipped in `instances/reference`.
pub fn shared(relative: &str) -> Option<Instance> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("instances/reference")
        .join(relative);
    Some(io::read_instance_file(&path).expect("readable reference instance"))
}

/// Small, medium and RHTP-sized instances: generated ones always, shared
/// files when present.
pub fn sized_instances() -> Vec<Named> {
    let generated = |nodes: usize, route: GeneratedRoute, seed: u64| {
        generate(&GeneratorConfig {
            nodes,
            targets: 5,
            density: 0.3,
            route,
            seed,
        })
        .expect("a valid generator configuration")
    };
    let mut all = vec![
        named(
            "small",
            "generated path",
            generated(15, GeneratedRoute::Path, 1),
        ),
        named(
            "medium",
            "generated tour",
            generated(30, GeneratedRoute::Tour, 2),
        ),
    ];
    for (class, file) in [
        ("small", "tsplib/burma14.tsp"),
        ("medium", "tsplib/att48.tsp"),
        ("medium", "gtsplib/11eil51.gtsp"),
        ("rhtp", "rhtp/partition-levels-scene-4.json"),
        ("rhtp", "rhtp/rhtp-like-60-302.json"),
    ] {
        if let Some(instance) = shared(file) {
            let name = Path::new(file)
                .file_stem()
                .map(|stem| stem.to_string_lossy().into_owned())
                .unwrap_or_default();
            all.push(named(class, &name, instance));
        }
    }
    all
}
