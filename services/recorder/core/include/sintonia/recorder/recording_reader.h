// Reading recordings back, in one include: per-file inspection, the samples and events of a loop,
// datasets between two markers with their loss figures, CSV export and dataset files.
#pragma once

#include "sintonia/recorder/dataset.h"
#include "sintonia/recorder/dataset_export.h"
#include "sintonia/recorder/inspection.h"
#include "sintonia/recorder/loop_recording.h"
