//! Errors of the point-set optimizers: invalid input points or parameters, each carrying the
//! offending value.

/// Why an optimizer refused its input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OptimizeError {
    /// The optimizer needs at least `min` points.
    #[error("{n} points given, but this optimizer needs at least {min}")]
    TooFewPoints {
        /// Number of points given.
        n: usize,
        /// The smallest number accepted.
        min: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error("point {index} is not finite: ({x}, {y})")]
    NonFinitePoint {
        /// Input index of the point.
        index: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
    },
    /// Two points coincide on the unit torus (after wrapping into [0, 1)²).
    #[error("points {first} and {second} coincide at ({x}, {y}) on the unit torus")]
    DuplicatePoint {
        /// The smaller input index.
        first: usize,
        /// The larger input index.
        second: usize,
        /// The common x coordinate, wrapped into [0, 1).
        x: f64,
        /// The common y coordinate, wrapped into [0, 1).
        y: f64,
    },
    /// A parameter is out of its range.
    #[error("parameter {name} = {value} is out of range ({expected})")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// The periodic Voronoi diagram could not be built (e.g. all points on one line even with
    /// every periodic copy added); carries the reason.
    #[error("the periodic Voronoi diagram could not be built: {0}")]
    Degenerate(String),
}

/// Checks that every point is finite; the first offender is reported.
pub(crate) fn check_finite(points: &[crate::DVec2]) -> Result<(), OptimizeError> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(OptimizeError::NonFinitePoint { index, x: points[index].x, y: points[index].y }),
        None => Ok(()),
    }
}

/// Checks that no two points are bitwise equal (callers wrap them into [0, 1)² first); the
/// pair with the smallest indices among the sorted duplicates is reported.
pub(crate) fn check_distinct(points: &[crate::DVec2]) -> Result<(), OptimizeError> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let key = |i: usize| (points[i].x.to_bits(), points[i].y.to_bits());
    order.sort_unstable_by_key(|&i| (key(i), i));
    for w in order.windows(2) {
        if key(w[0]) == key(w[1]) {
            let (first, second) = (w[0].min(w[1]), w[0].max(w[1]));
            return Err(OptimizeError::DuplicatePoint {
                first,
                second,
                x: points[first].x,
                y: points[first].y,
            });
        }
    }
    Ok(())
}
