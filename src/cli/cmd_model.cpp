// `landsight model ...`: model files: import / export the on-board (Paparazzi) format, describe.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/cli_common.h"
#include "landsight/error.h"
#include "landsight/model.h"
#include "learn/paparazzi_format.h"

namespace landsight::cli {
namespace {

struct ModelOptions {
  std::string dictionary, linear_map, output, model;
  int textons = kPaparazziTextons;
  int patch_size = kPaparazziPatchSize;
  int patches = kPaparazziPatchesPerImage;
};

int run_import(const ModelOptions& o) {
  if (o.output.empty()) throw Error("model import-paparazzi: -o MODEL is required");
  PaparazziImportParams p;
  p.textons = o.textons;
  p.patch_size = o.patch_size;
  p.patches_per_image = o.patches;
  Model model = import_paparazzi(o.dictionary, o.linear_map, p);
  model.params.source = "import-paparazzi " + std::filesystem::path(o.dictionary).filename().string() + " " +
                        std::filesystem::path(o.linear_map).filename().string();
  save_model(model, o.output);
  std::cerr << "imported " << model.dictionary.textons << " textons of " << model.dictionary.patch_size << "x"
            << model.dictionary.patch_size << " (uyvy) into '" << o.output << "'\n";
  return 0;
}

int run_export(const ModelOptions& o) {
  const Model model = load_model(o.model);
  const std::filesystem::path dir = o.output;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw Error("cannot create folder '" + o.output + "'" + (ec ? ": " + ec.message() : std::string()));
  }
  export_paparazzi(model, dir / "Dictionary_00000.dat", dir / "LinearMap_00000.dat");
  std::cerr << "wrote '" << (dir / "Dictionary_00000.dat").string() << "' and '"
            << (dir / "LinearMap_00000.dat").string() << "'\n";
  return 0;
}

int run_info(const ModelOptions& o) {
  const Model model = load_model(o.model);
  emit("", describe_model(model));
  return 0;
}

}  // namespace

void add_model_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<ModelOptions>();
  CLI::App* cmd = app.add_subcommand("model", "Model files: import/export the on-board format, describe");
  cmd->require_subcommand(1, 1);

  CLI::App* imp = cmd->add_subcommand("import-paparazzi", "Import the on-board SSL module's Dictionary/LinearMap files");
  imp->footer(
      "Reads the Paparazzi SSL module's text files (one number per line): the dictionary "
      "(textons x patch x patch x 2 UYVY values) and the linear map (intercept, then one weight "
      "per texton), and writes a landsight model (pixel format uyvy, K = --patches, no "
      "classifier, no roughness threshold).");
  imp->add_option("--dictionary", o->dictionary, "Dictionary_<n>.dat")->required()->type_name("FILE");
  imp->add_option("--linear-map", o->linear_map, "LinearMap_<n>.dat")->required()->type_name("FILE");
  imp->add_option("--textons", o->textons, "Texton count of the files")->capture_default_str();
  imp->add_option("--patch-size", o->patch_size, "Patch side in px")->capture_default_str();
  imp->add_option("--patches", o->patches, "Patches per image K the map was trained with (histogram / K)")
      ->capture_default_str();
  imp->add_option("-o,--output", o->output, "Model file to write (atomically)")->required()->type_name("MODEL");
  imp->callback([o, &action] { action = [o] { return run_import(*o); }; });

  CLI::App* exp = cmd->add_subcommand("export-paparazzi", "Export a uyvy model in the on-board format");
  exp->footer("Writes DIR/Dictionary_00000.dat and DIR/LinearMap_00000.dat (each atomically; DIR is created). "
              "Only uyvy models can be exported; the classifier and parameters are not part of that format.");
  exp->add_option("MODEL", o->model, "Model file")->required();
  exp->add_option("-o,--output", o->output, "Output folder")->required()->type_name("DIR");
  exp->callback([o, &action] { action = [o] { return run_export(*o); }; });

  CLI::App* info = cmd->add_subcommand("info", "Describe a model file");
  info->add_option("MODEL", o->model, "Model file")->required();
  info->callback([o, &action] { action = [o] { return run_info(*o); }; });
}

}  // namespace landsight::cli
