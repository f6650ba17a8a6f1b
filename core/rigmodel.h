/* rigmodel: the rig model, the drop rig of Fig. 3 and 5 (Eq. 8-12) carrying the gear of
 * Fig. 4 (Eq. 13-15): the basket on its guides meets the lift-simulation actuators' caps
 * through their pads, the strut is inclined at the attitude and bends fore and aft, the wheel
 * turns under the platform's friction. docs/model.md gives the equations. Callers run it with
 * drop_run(g, rig, DROP_RIG, ...) (drop.h); this header is the model layer's. */
#ifndef DROPTEST_RIGMODEL_H
#define DROPTEST_RIGMODEL_H

struct drop_model_ops;

/* The rig model's table (model.h), registered in drop_models[] (core/drop.c). */
extern const struct drop_model_ops drop_model_rig;

#endif
