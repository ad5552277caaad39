#pragma once

namespace autogdm {

// autogdm run DIR [--config FILE] [--force]: every stage in order, skipping those up to date.
int run_command(int argc, char** argv);

}  // namespace autogdm
