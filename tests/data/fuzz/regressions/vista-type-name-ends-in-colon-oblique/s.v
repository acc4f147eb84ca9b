V-data 2 {
	image: imag: {
		data: 0
		length: 48
		nbands: 2
		nframes: 2
		nrows: 3
		ncolumns: 4
		repn: short
		voxel: "2 1.000000 2.500000"
		voxmesh_origin: "-10.000000 20.000000 5.500000"
		voxmesh_direction: double
	}
}

,.0-/,.0-/,.0-/,.0-/,.0-