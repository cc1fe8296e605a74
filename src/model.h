/*
** model.h -- text views of a compiled bond graph shared by `shiftlab model`
** and the report.
*/
#ifndef SL_MODEL_H
#define SL_MODEL_H

#include "bg.h"

/* Graphviz DOT of the causal bond graph: half arrow = power direction, bar =
** causal stroke at the end that receives effort. Appends to o. */
void model_dot(const bg_graph *g, bg_prog *p, const char *title, sl_buf *o);

#endif
