/*
 * export.h — tables and meshes from a result JSON (API.md "Result"): CSV for
 * spreadsheets and legacy VTK for ParaView. Used by `avanet run --csv/--vtk` and by
 * GET /api/v1/jobs/{id}/result?format=csv|vtk. Inputs are borrowed; every returned
 * string is the caller's to free().
 */
#ifndef AVANET_EXPORT_H
#define AVANET_EXPORT_H

#include <cjson/cJSON.h>

/** CSV of the wires: index,a,b,kind,tension_n,utilisation. NULL on a malformed result. */
char *av_csv_wires(const cJSON *result);
/** CSV of the fixed points: node,x1_m,x2_m,x3_m,f1_n,f2_n,f3_n. */
char *av_csv_fixed_points(const cJSON *result);
/** CSV of the poles: pole,x2_m,force_n,line_of_action_m,row,profile_n. */
char *av_csv_poles(const cJSON *result);
/** All three tables in one text, each after a "# name" line (the HTTP ?format=csv). */
char *av_csv_all(const cJSON *result);
/** Legacy VTK polydata of the net: lines with tension_n and utilisation cell data. */
char *av_vtk_net(const cJSON *result);
/** Legacy VTK structured grid of the snow cross-section with its three fields. */
char *av_vtk_snow(const cJSON *result);

#endif
