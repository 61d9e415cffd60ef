//! The solver builder: an instance, settings, and whatever plugins, starting
//! route and observer the caller registers ([`Solver`]). [`crate::solve`] is
//! the one-line path with the built-in plugins only.

use crate::branch::BranchingRule;
use crate::cuts::separators::{
    BlossomSeparator, CoverageSeparator, EdgeNodeSeparator, NodeClusterSeparator, SubtourSeparator,
};
use crate::error::SolveError;
use crate::heur::plugins::{
    CoverSearchHeuristic, GreedyCoverHeuristic, IteratedTourHeuristic, RelaxationRoundingHeuristic,
};
use crate::model::Instance;
use crate::nodesel::NodeSelector;
use crate::plugin::{Observer, PluginStats, PrimalHeuristic, Schedule, Separator};
use crate::relax::Relaxation;
use crate::search::{Extras, Search};
use crate::settings::{Settings, SettingsError};
use crate::solution::Solution;

/// A plugin with its schedule and counters, as the search holds it.
pub(crate) struct Registered<P: ?Sized> {
    pub(crate) plugin: Box<P>,
    pub(crate) schedule: Schedule,
    pub(crate) stats: PluginStats,
}

impl<P: ?Sized> Registered<P> {
    fn new(plugin: Box<P>, schedule: Schedule, name: &str) -> Self {
        Registered {
            plugin,
            schedule,
            stats: PluginStats {
                name: name.to_string(),
                ..PluginStats::default()
            },
        }
    }
}

/// Plugins with their own names and schedules, as `describe` reads them.
fn registered<P: ?Sized>(
    plugins: Vec<Box<P>>,
    describe: impl Fn(&P) -> (String, Schedule),
) -> Vec<Registered<P>> {
    plugins
        .into_iter()
        .map(|plugin| {
            let (name, schedule) = describe(&plugin);
            Registered::new(plugin, schedule, &name)
        })
        .collect()
}

/// The plugins of a search: built-in ones first, then the caller's, each
/// with the schedule the settings give it, ordered by decreasing priority
/// (ties in registration order).
pub(crate) struct PluginSet {
    pub(crate) separators: Vec<Registered<dyn Separator>>,
    pub(crate) heuristics: Vec<Registered<dyn PrimalHeuristic>>,
}

impl PluginSet {
    /// The built-in plugins and `extra` ones, scheduled by `settings`.
    ///
    /// # Errors
    /// [`SettingsError::UnknownPlugin`] when a schedule of the settings
    /// names no plugin.
    pub(crate) fn assemble(
        settings: &Settings,
        extra_separators: Vec<Box<dyn Separator>>,
        extra_heuristics: Vec<Box<dyn PrimalHeuristic>>,
    ) -> Result<Self, SettingsError> {
        let mut separators: Vec<Box<dyn Separator>> = vec![
            Box::new(CoverageSeparator),
            Box::new(crate::cuts::coverage_connectivity::CoverageConnectivitySeparator::default()),
            Box::new(SubtourSeparator::default()),
            Box::new(NodeClusterSeparator),
            Box::new(BlossomSeparator),
            Box::new(EdgeNodeSeparator),
        ];
        separators.extend(extra_separators);
        let mut heuristics: Vec<Box<dyn PrimalHeuristic>> = vec![
            Box::new(GreedyCoverHeuristic),
            Box::new(CoverSearchHeuristic::default()),
            Box::new(RelaxationRoundingHeuristic {
                frequency: settings.heuristic_frequency,
            }),
            Box::new(IteratedTourHeuristic::default()),
        ];
        heuristics.extend(extra_heuristics);
        let mut separators = registered(separators, |plugin| {
            (plugin.name().to_string(), plugin.default_schedule())
        });
        let mut heuristics = registered(heuristics, |plugin| {
            (plugin.name().to_string(), plugin.default_schedule())
        });
        for (name, schedule) in &settings.schedules {
            let separator = separators
                .iter_mut()
                .find(|entry| &entry.stats.name == name);
            let heuristic = heuristics
                .iter_mut()
                .find(|entry| &entry.stats.name == name);
            match (separator, heuristic) {
                (Some(entry), _) => entry.schedule = *schedule,
                (None, Some(entry)) => entry.schedule = *schedule,
                (None, None) => {
                    let known: Vec<&str> = separators
                        .iter()
                        .map(|entry| entry.stats.name.as_str())
                        .chain(heuristics.iter().map(|entry| entry.stats.name.as_str()))
                        .collect();
                    return Err(SettingsError::UnknownPlugin {
                        name: name.clone(),
                        known: known.join(", "),
                    });
                }
            }
        }
        // Stable: ties keep registration order.
        separators.sort_by_key(|entry| std::cmp::Reverse(entry.schedule.priority));
        heuristics.sort_by_key(|entry| std::cmp::Reverse(entry.schedule.priority));
        Ok(PluginSet {
            separators,
            heuristics,
        })
    }
}

/// A solve with plugins of the caller's.
///
/// ```
/// use covertour::model::{Demand, Distances, Instance, Node, RouteKind, Target};
/// use covertour::{Settings, Solver, Status};
///
/// let nodes = vec![
///     Node { position: Some((0.0, 0.0)), ..Node::with_cost(0.0) },
///     Node { position: Some((1.0, 1.0)), ..Node::with_cost(1.0) },
///     Node { position: Some((2.0, 0.0)), ..Node::with_cost(0.0) },
/// ];
/// let targets = vec![Target { demand: Demand::Probability(0.7), cover: vec![(1, 0.8)] }];
/// let instance = Instance::new(
///     "tiny", RouteKind::Path { start: 0, end: 2 }, nodes, Distances::Euclidean, 1.0, targets,
/// )?;
/// let solution = Solver::new(&instance, Settings::default())
///     .with_start(vec![0, 1, 2])
///     .solve()?;
/// assert_eq!(solution.status, Status::Optimal);
/// assert!(solution.stats.plugins.iter().any(|plugin| plugin.name == "subtour"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Solver<'a> {
    instance: &'a Instance,
    settings: Settings,
    separators: Vec<Box<dyn Separator>>,
    heuristics: Vec<Box<dyn PrimalHeuristic>>,
    extras: Extras<'a>,
}

impl<'a> Solver<'a> {
    /// A solver for `instance` with `settings` and the built-in plugins.
    pub fn new(instance: &'a Instance, settings: Settings) -> Self {
        Solver {
            instance,
            settings,
            separators: Vec::new(),
            heuristics: Vec::new(),
            extras: Extras::default(),
        }
    }

    /// Registers a separator (after the built-in ones of equal priority).
    pub fn with_separator(mut self, separator: impl Separator + 'static) -> Self {
        self.separators.push(Box::new(separator));
        self
    }

    /// Registers a primal heuristic (after the built-in ones of equal
    /// priority).
    pub fn with_heuristic(mut self, heuristic: impl PrimalHeuristic + 'static) -> Self {
        self.heuristics.push(Box::new(heuristic));
        self
    }

    /// Branches with this rule instead of [`Settings::branching`].
    pub fn with_branching_rule(mut self, rule: impl BranchingRule + 'static) -> Self {
        self.extras.branching = Some(Box::new(rule));
        self
    }

    /// Selects nodes with this selector instead of
    /// [`Settings::node_selection`].
    pub fn with_node_selector(mut self, selector: impl NodeSelector + 'static) -> Self {
        self.extras.node_selector = Some(Box::new(selector));
        self
    }

    /// Solves the relaxations with this backend instead of
    /// [`Settings::backend`] (the fallback of
    /// [`Settings::unreliable_fallback`] still applies).
    pub fn with_relaxation(mut self, relaxation: impl Relaxation + 'static) -> Self {
        self.extras.relaxation = Some(Box::new(relaxation));
        self
    }

    /// Starts from this route (a node sequence as
    /// [`Instance::check_route`] takes it), the first incumbent.
    pub fn with_start(mut self, route: Vec<usize>) -> Self {
        self.extras.start = Some(route);
        self
    }

    /// Sends progress events, new incumbents and bound changes to
    /// `observer`.
    pub fn with_observer(mut self, observer: impl Observer + 'a) -> Self {
        self.extras.observer = Some(Box::new(observer));
        self
    }

    /// Solves.
    ///
    /// # Errors
    /// [`SolveError`] for invalid settings, a schedule naming no plugin, two
    /// plugins of one kind with one name, an illegal starting route, or a
    /// lazy instance's distance oracle that broke its contract.
    /// Infeasibility and limits are a [`crate::Status`] on the solution.
    pub fn solve(self) -> Result<Solution, SolveError> {
        let Solver {
            instance,
            settings,
            separators,
            heuristics,
            extras,
        } = self;
        settings.validate()?;
        if let Some(start) = &extras.start {
            instance.check_route(start)?;
        }
        let plugins = PluginSet::assemble(&settings, separators, heuristics)?;
        for (kind, names) in [
            (
                "separator",
                plugins
                    .separators
                    .iter()
                    .map(|entry| entry.stats.name.as_str())
                    .collect::<Vec<_>>(),
            ),
            (
                "heuristic",
                plugins
                    .heuristics
                    .iter()
                    .map(|entry| entry.stats.name.as_str())
                    .collect(),
            ),
        ] {
            for (index, name) in names.iter().enumerate() {
                if names[..index].contains(name) {
                    return Err(SolveError::DuplicatePlugin {
                        kind,
                        name: name.to_string(),
                    });
                }
            }
        }
        let solution = Search::new(instance, &settings, plugins, extras).run();
        match instance.distance_violation() {
            Some(violation) => Err(SolveError::InvalidDistance(violation)),
            None => Ok(solution),
        }
    }
}
