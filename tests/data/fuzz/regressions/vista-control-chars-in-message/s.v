V-data 2 {
	image:  _1ö
		data: 0
		length: 3
		nbands: 2
		nrows: 1e-320
		ncolumns: 4
		repn: bit
		voxel: "0.5 1 2"
	}
}

cå