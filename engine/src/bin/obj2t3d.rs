//! `obj2t3d`: converts an OBJ into the engine's `.t3d` mesh format, or describes a mesh.
//!
//! ```text
//! obj2t3d [--root DIR] IN.obj OUT.t3d    convert (OUT is replaced atomically)
//! obj2t3d [--root DIR] --info FILE       one JSON line about an .obj or .t3d
//! ```
//! Exit 0 on success, 1 with `error: ...` (naming the file) on stderr for any bad input. A failed
//! conversion creates no output and leaves an existing one untouched. Inputs are read through
//! `engine::assets::io`: a FIFO, a device or an over-sized file is refused at once.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use engine::assets::io::{MAX_MESH_FILE_BYTES, open_regular_file, read_regular_file};
use engine::assets::{
    IMPORTER_VERSION, ImportOptions, MeshData, SourceStamp, T3D_MAGIC, T3dFile, import_obj,
    read_t3d, source_hash, write_t3d,
};

const USAGE: &str =
    "usage: obj2t3d [--root DIR] IN.obj OUT.t3d\n       obj2t3d [--root DIR] --info FILE";

enum Command {
    Convert { input: PathBuf, output: PathBuf },
    Info { file: PathBuf },
}

fn parse_args(args: &[String]) -> Result<(Command, ImportOptions), String> {
    let mut options = ImportOptions::default();
    let mut info = false;
    let mut paths = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--info" => info = true,
            "--root" => {
                let dir = it.next().ok_or("--root needs a folder")?;
                options.asset_root = Some(PathBuf::from(dir));
            }
            "-h" | "--help" => return Err(USAGE.to_owned()),
            s if s.starts_with("--") => return Err(format!("unknown option {s}\n{USAGE}")),
            s => paths.push(PathBuf::from(s)),
        }
    }
    let command = match (info, paths.as_slice()) {
        (true, [file]) => Command::Info { file: file.clone() },
        (false, [input, output]) => Command::Convert {
            input: input.clone(),
            output: output.clone(),
        },
        _ => return Err(USAGE.to_owned()),
    };
    Ok((command, options))
}

/// Whether `path` is to be read as a `.t3d` (by its magic, else by its extension). Only a
/// regular file is opened: opening a FIFO would block.
fn is_t3d(path: &Path) -> Result<bool, String> {
    use std::io::Read;
    let (mut file, _) = open_regular_file(path, MAX_MESH_FILE_BYTES).map_err(|e| e.to_string())?;
    let mut magic = [0u8; 8];
    let by_bytes = file.read_exact(&mut magic).is_ok() && magic == T3D_MAGIC;
    Ok(by_bytes
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("t3d")))
}

fn info_json(mesh: &MeshData, warnings: Vec<String>) -> String {
    let b = &mesh.bounds;
    // Written by hand to keep the documented key order.
    format!(
        r#"{{"vertices":{},"triangles":{},"submeshes":{},"bounds":{},"warnings":{}}}"#,
        mesh.vertices.len(),
        mesh.triangle_count(),
        mesh.submeshes.len(),
        serde_json::Value::from(vec![b.min.to_vec(), b.max.to_vec()]),
        serde_json::Value::from(warnings),
    )
}

fn run(command: Command, options: &ImportOptions) -> Result<(), String> {
    match command {
        Command::Info { file } => {
            let line = if is_t3d(&file)? {
                let t = read_t3d(&file).map_err(|e| e.to_string())?;
                info_json(
                    &t.mesh,
                    t.warnings.iter().map(|w| w.message.clone()).collect(),
                )
            } else {
                let m = import_obj(&file, options).map_err(|e| e.to_string())?;
                info_json(&m.mesh, m.report.messages())
            };
            println!("{line}");
            Ok(())
        }
        Command::Convert { input, output } => {
            let now = std::time::SystemTime::now();
            let meta = std::fs::metadata(&input)
                .map_err(|e| format!("{}: cannot read: {e}", input.display()))?;
            let bytes =
                read_regular_file(&input, MAX_MESH_FILE_BYTES).map_err(|e| e.to_string())?;
            // As the OBJ cache records it, so OUT can serve as `IN`'s cache beside it.
            let stamp = match SourceStamp::from_metadata(&meta, now) {
                s if s.size == bytes.len() as u64 => s,
                _ => SourceStamp::UNKNOWN,
            };
            let model = engine::assets::import_obj_bytes(&input, &bytes, options)
                .map_err(|e| e.to_string())?;
            for w in &model.report.warnings {
                eprintln!("warning: {w}");
            }
            let file = T3dFile {
                mesh: model.mesh,
                source_hash: source_hash(&bytes),
                importer_version: IMPORTER_VERSION,
                source_stamp: stamp,
                material_libraries: model.material_libraries,
                warnings: model
                    .report
                    .warnings
                    .into_iter()
                    .filter(|w| w.kind.is_geometry())
                    .collect(),
            };
            write_t3d(&output, &file).map_err(|e| e.to_string())
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (command, options) = match parse_args(&args) {
        Ok(c) => c,
        Err(msg) => {
            eprintln!("error: {msg}");
            return ExitCode::from(1);
        }
    };
    let what = match &command {
        Command::Convert { input, .. } => input.display().to_string(),
        Command::Info { file } => file.display().to_string(),
    };
    // The library never panics on file input; should a bug slip through, still exit 1 (not 101).
    match std::panic::catch_unwind(|| run(command, &options)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
        Err(_) => {
            eprintln!("error: {what}: internal error while processing this file");
            ExitCode::from(1)
        }
    }
}
