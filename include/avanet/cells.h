/*
 * cells.h — how a cell size becomes the snow grid's rows and columns (DESIGN.md
 * section 3): one rule shared by the design validator (condition (47), size limits,
 * cost estimate) and the grid builder, so both see the same cells.
 *
 * Rows: each layer is cut into whole rows of equal height. A layer gets
 * ceil(h_l / cell_m) rows, raised to AV_MIN_ROWS_PER_LAYER so that a thin layer still
 * resolves its shear profile, but that raise never goes below the RVE radius: extra rows
 * are added only while h_l / rows > r_e (condition (47)). A layer thinner than r_e still
 * gets one row (and then fails (47)).
 * Columns: ceil(w / cell_m), at least one; a scene where nothing varies across the
 * slope uses one column instead (av_scene_columns(), scene.h).
 */
#ifndef AVANET_CELLS_H
#define AVANET_CELLS_H

#ifdef __cplusplus
extern "C" {
#endif

/** Rows a layer gets at least, where condition (47) allows it. */
#define AV_MIN_ROWS_PER_LAYER 3
/** Cap on rows or columns returned (guards the int against absurd sizes). */
#define AV_CELLS_COUNT_CAP 100000000

/**
 * Number of rows of a layer of thickness_m (> 0) for a target cell size cell_m (> 0),
 * given the layer's RVE radius rve_radius_m (>= 0, av_rve_radius_m()). >= 1.
 */
int av_layer_rows(double thickness_m, double cell_m, double rve_radius_m);

/** Number of columns across a width_m (> 0) for a target cell size cell_m (> 0). >= 1. */
int av_grid_columns(double width_m, double cell_m);

#ifdef __cplusplus
}
#endif
#endif
