use std::time::Instant;
fn fib(n: usize) -> Vec<[f64;3]> { let g = std::f64::consts::PI*(3.0-5f64.sqrt()); (0..n).map(|i|{let z=1.0-(2.0*i as f64+1.0)/n as f64; let r=(1.0-z*z).sqrt(); let p=g*i as f64; [r*p.cos(), r*p.sin(), z]}).collect() }
fn qh_vol(pts: &[[f64;3]]) -> f64 {
    let qh = qhull::Qh::builder().compute(true).triangulate(true).build_from_iter(pts.iter().map(|p| p.to_vec())).unwrap();
    let mut c=[0.0;3]; for p in pts { for k in 0..3 { c[k]+=p[k]/pts.len() as f64; } }
    let mut v=0.0;
    for f in qh.facets() { let verts=f.vertices().unwrap(); let vs: Vec<&[f64]> = verts.iter().filter_map(|v| v.point()).collect(); if vs.len()!=3 {continue;}
      let a=[vs[0][0]-c[0],vs[0][1]-c[1],vs[0][2]-c[2]]; let b=[vs[1][0]-c[0],vs[1][1]-c[1],vs[1][2]-c[2]]; let d=[vs[2][0]-c[0],vs[2][1]-c[1],vs[2][2]-c[2]];
      v += (a[0]*(b[1]*d[2]-b[2]*d[1]) - a[1]*(b[0]*d[2]-b[2]*d[0]) + a[2]*(b[0]*d[1]-b[1]*d[0])).abs()/6.0; }
    v
}
fn parry_vol(pts: &[[f64;3]]) -> f64 {
    use parry3d_f64::math::Vector;
    let p: Vec<Vector> = pts.iter().map(|q| Vector::new(q[0],q[1],q[2])).collect();
    let (v, idx) = parry3d_f64::transformation::convex_hull(&p);
    let mut vol=0.0f64; for t in idx { let a=v[t[0] as usize]; let b=v[t[1] as usize]; let c=v[t[2] as usize]; vol += a.dot(b.cross(c))/6.0; }
    vol.abs()
}
fn main() {
    for f in ["/tmp/agg_small.txt", "/tmp/agg_d96.txt"] {
        let s = std::fs::read_to_string(f).unwrap();
        let rows: Vec<[f64;4]> = s.lines().map(|l| { let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect(); [v[0],v[1],v[2],v[3]] }).collect();
        for nd in [1usize, 42, 100] {
            let dirs = if nd==1 { vec![[0.0;3]] } else { fib(nd) };
            let pts: Vec<[f64;3]> = rows.iter().flat_map(|r| dirs.iter().map(move |u| [r[0]+r[3]*u[0], r[1]+r[3]*u[1], r[2]+r[3]*u[2]])).collect();
            let t=Instant::now(); let a=qh_vol(&pts); let ta=t.elapsed().as_secs_f64();
            let t=Instant::now(); let b=parry_vol(&pts); let tb=t.elapsed().as_secs_f64();
            println!("{f} dirs {nd} points {} qhull {a:.9e} {ta:.3}s parry {b:.9e} {tb:.3}s rel {:.2e}", pts.len(), (b-a)/a);
        }
    }
}
