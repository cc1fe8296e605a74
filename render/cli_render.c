/*
** cli_render.c -- the commands that draw: report, plot, animate, compare.
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "run.h"

int cli_report(cli_args *a)
{
    fprintf(stderr, "shiftlab: report: not built yet\n");
    return SL_EXIT_INPUT;
}

int cli_plot(cli_args *a)
{
    fprintf(stderr, "shiftlab: plot: not built yet\n");
    return SL_EXIT_INPUT;
}

int cli_animate(cli_args *a)
{
    fprintf(stderr, "shiftlab: animate: not built yet\n");
    return SL_EXIT_INPUT;
}

int cli_compare(cli_args *a)
{
    fprintf(stderr, "shiftlab: compare: not built yet\n");
    return SL_EXIT_INPUT;
}
