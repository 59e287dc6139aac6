use crate::kernels::KernelId;

pub fn list() -> anyhow::Result<i32> {
    println!("adapters (select with --adapter INDEX or a name substring):");
    let adapters = crate::gpu::list_adapters();
    if adapters.is_empty() {
        println!(
            "  none found (install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers`)"
        );
    }
    for a in &adapters {
        println!(
            "  [{}] {} ({}, {}, driver {} {})",
            a.index, a.name, a.backend, a.device_type, a.driver, a.driver_info
        );
    }
    println!("\nkernels:");
    for k in KernelId::ALL {
        println!("  {:<16} [{}] {}", k.name(), k.family(), k.description());
    }
    println!("\nscenes (builtin, usable by name from any directory):");
    for (name, desc) in crate::scene::builtin_scenes() {
        println!("  {name:<16} {desc}");
    }
    println!("\ngenerators (sizes follow N):");
    for (name, usage) in crate::scene::generators() {
        println!("  {name:<16} {usage}");
    }
    Ok(0)
}
