V-data 2 {
	image: scanner-xyz
		data: 999999999999999999999999999999
		length: 3
		nbands: 2
		nrows: 3
		ncolumns: 4
		repn: bit
		voxel: " 1 2"{	}
}

cå