/* neckmon model, private: the muscle file reader (muscles.c) and the Millard curves (millard.c) */
#ifndef NM_MODEL_MUSCLES_H
#define NM_MODEL_MUSCLES_H

#include <cjson/cJSON.h>

#include "neckmon/model.h"

/* the deck's top-level "muscles" value: absent or an empty array (no muscles), or the name of a
 * muscle file relative to the deck's folder; fills m->nmus, m->mus, m->mlaw. The bodies' neutral
 * CoMs must be set. deck_file names the deck in errors and locates the muscle file. */
nm_status nm_model_muscles(nm_model *m, const cJSON *item, const char *deck_file, nm_error *err);

/* the three Millard curves from their parameters (OpenSim's names); 0 if the parameters are out of
 * the range OpenSim accepts */
int nm_millard_active(nm_bezier *b, double x0, double x1, double x3, double ylow, double dydx,
                      double curviness);
int nm_millard_passive(nm_bezier *b, double e0, double e1, double klow, double kiso,
                       double curviness);
int nm_millard_velocity(nm_bezier *b, double dydx_c, double dydx_near_c, double dydx_iso,
                        double dydx_e, double dydx_near_e, double fmax_e, double curv_c,
                        double curv_e);
double nm_bezier_eval(const nm_bezier *b, double x, double *slope);
void nm_mcurve_build(nm_mcurve *c, const nm_bezier *b);
void nm_mcurve2_build(nm_mcurve2 *c, const nm_bezier *act, const nm_bezier *pas);

/* SHA-256 of a buffer (model.c), with the processor's SHA extensions where it has them, and
 * the portable C alone (the same digest; for tests) */
void nm_model_sha256_hex(const void *data, size_t n, char hex[65]);
void nm_model_sha256_hex_portable(const void *data, size_t n, char hex[65]);
/* the SHA-256 (hex) of the file at path, read a few pages at a time; 0 if it cannot be read */
int nm_model_sha256_file(const char *path, char hex[65]);

#endif
