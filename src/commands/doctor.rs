/// `vispi doctor`: loads ONNX Runtime the way inference will and says where it came from.
pub fn run() -> anyhow::Result<()> {
    let runtime = inference::runtime::init()?;
    let info = &runtime.info;
    println!(
        "ONNX Runtime  {} (from {})",
        info.path.display(),
        info.source
    );
    println!("              {}", info.build);
    Ok(())
}
