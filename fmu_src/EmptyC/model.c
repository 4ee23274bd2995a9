/* The do-nothing baseline: the cost of this FMU is the cost of the importer's loop. */
#include "fmu_model.h"

void model_reset(ModelData *model) { set_start_values(&model->var); }

fmi2Status model_initialize(ModelData *model, const FmuLogger *log)
{
    (void)log;
    model->var.y = model->var.u;
    return fmi2OK;
}

fmi2Status model_do_step(ModelData *model, double time, double step, const FmuLogger *log)
{
    (void)time;
    (void)step;
    (void)log;
    model->var.y = model->var.u;
    return fmi2OK;
}
